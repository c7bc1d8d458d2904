/**
 * The video / image-set mode's logic: turns user actions into state changes and worker requests, and the worker's
 * events for its localize runs into results. Views only read the store and call these actions.
 *
 * Flow: a drop or pick -> openSelection (the clear message for HEVC / not a video; a failed file keeps the
 * previous one) -> sampleFrames (previews for the strip) -> Run sends `localize` with the frame names, keyframes,
 * baseline and mode; the worker asks for each frame (`frame-request`) and this side answers from a FrameServer
 * (decoded video frames or image files); every `localized-frame` lands in `results` as it arrives.
 */
import type { AppState, MessageKind, Store } from '../shell/state.ts';
import { createStore } from '../shell/state.ts';
import type { InferenceClient } from '../../src/worker/client.ts';
import type { WorkerEvent } from '../../src/worker/protocol.ts';
import { frameServerFor, openSelection, sampleFrames, type FrameServer, type OpenedSelection } from './frame-input.ts';
import {
  checkSampling,
  effectiveKeyframes,
  initialVideoState,
  parseBaseline,
  withKeyframe,
  type ActiveRun,
  type BaselineForm,
  type FrameItem,
  type SamplingForm,
  type VideoModeState,
} from './state.ts';
import { errorMessage } from '../../src/common/error-message.ts';
import {
  advancedRun,
  cancelledRun,
  missingModel,
  OwnRequests,
  progressedRun,
  queuedRun,
  startedRun,
} from '../shell/mode-run.ts';

export interface VideoActions {
  openFiles(files: File[]): void;
  setSampling(form: SamplingForm): void;
  setKeyframe(which: 'A' | 'B', position: number): void;
  setBaseline(form: BaselineForm): void;
  setSequential(on: boolean): void;
  select(position: number | null): void;
  setFrustumScale(scale: number): void;
  setShowMotion(on: boolean): void;
  setResolution(resolution: 224 | 512): void;
  run(): void;
  cancel(): void;
}

export interface VideoModeDeps {
  app: Store<AppState>;
  client: Pick<InferenceClient, 'send' | 'cancel' | 'answerFrame' | 'inspect'>;
  message(kind: MessageKind, topic: string, text: string): void;
  clearTopic(topic: string): void;
  updateResolution(resolution: 224 | 512): void;
}

export interface VideoModeController {
  store: Store<VideoModeState>;
  actions: VideoActions;
  /** Handles a worker event if it belongs to a video-mode run; returns whether it did. */
  handleEvent(event: WorkerEvent): boolean;
  /** The worker died (and was restarted): the running localization is gone. */
  onWorkerCrash(): void;
}

export const TOPIC_INPUT = 'video-input';
export const TOPIC_RUN = 'video-run';

const isAbort = (e: unknown, signal: AbortSignal): boolean =>
  signal.aborted && (e === signal.reason || (e instanceof DOMException && e.name === 'AbortError'));

export function createVideoMode(deps: VideoModeDeps): VideoModeController {
  const store = createStore<VideoModeState>(initialVideoState());
  const { set } = store;
  let selection: OpenedSelection | null = null;
  let loadAbort: AbortController | null = null;
  let server: FrameServer | null = null;
  const own = new OwnRequests();

  const closePreviews = (frames: readonly FrameItem[]): void => {
    const keep = new Set(store.get().frames);
    for (const f of frames) if (!keep.has(f)) f.preview.close();
  };

  const finishRun = (): void => {
    server?.close();
    server = null;
  };

  /** A run that ended without its summary: what it localized stays. */
  function endRun(status: 'cancelled' | 'failed', run: ActiveRun): void {
    finishRun();
    set((s) => ({
      run: null,
      outcome: { status, summary: null, elapsedMs: run.elapsedMs, localized: s.results.filter(Boolean).length },
    }));
  }

  function stopRun(): void {
    const run = store.get().run;
    if (run) deps.client.cancel(run.requestId);
    finishRun();
  }

  const inspector = {
    inspect: (file: File, previewSize: number) => deps.client.inspect(file, previewSize),
  };

  /** Decodes the previews of the current selection with the current sampling. */
  async function resample(): Promise<void> {
    const sel = selection;
    if (!sel) return;
    const form = store.get().sampling;
    const bad = checkSampling(form);
    if (bad) {
      deps.message('error', TOPIC_INPUT, bad);
      return;
    }
    loadAbort?.abort(new DOMException('superseded', 'AbortError'));
    const ac = new AbortController();
    loadAbort = ac;
    set({
      loading: {
        text: sel.kind === 'video' ? 'Decoding the sampled frames…' : 'Checking the images…',
        done: 0,
        total: null,
      },
    });
    try {
      const { frames, rejected } = await sampleFrames(sel, form, inspector, {
        signal: ac.signal,
        onProgress: (p) =>
          set({
            loading: {
              text:
                sel.kind === 'video'
                  ? `Decoding frame ${p.done} of ${p.total}…`
                  : `Checking image ${p.done} of ${p.total}…`,
              done: p.done,
              total: p.total,
            },
          }),
      });
      if (loadAbort !== ac) {
        for (const f of frames) f.preview.close();
        return;
      }
      loadAbort = null;
      const old = store.get().frames;
      set((s) => ({
        frames,
        loading: null,
        keyframes: null,
        selected: frames.length ? 0 : null,
        setup: null,
        results: [],
        resultsEpoch: s.resultsEpoch + 1,
        outcome: null,
      }));
      closePreviews(old);
      if (rejected.length) {
        deps.message(
          'warning',
          `${TOPIC_INPUT}-rejected`,
          `Left out: ${rejected.map((r) => (r.reason.startsWith(r.name) ? r.reason : `${r.name}: ${r.reason}`)).join(' · ')}`,
        );
      } else {
        deps.clearTopic(`${TOPIC_INPUT}-rejected`);
      }
      if (frames.length < 2)
        deps.message(
          'error',
          TOPIC_INPUT,
          `Localization needs at least 2 frames (two keyframes); this gives ${frames.length}.`,
        );
    } catch (e) {
      if (isAbort(e, ac.signal)) return;
      if (loadAbort === ac) loadAbort = null;
      set({ loading: null });
      deps.message('error', TOPIC_INPUT, errorMessage(e));
    }
  }

  const actions: VideoActions = {
    openFiles(files) {
      if (files.length === 0) return;
      loadAbort?.abort(new DOMException('superseded', 'AbortError'));
      const ac = new AbortController();
      loadAbort = ac;
      set({
        loading: {
          text: files.length === 1 ? `Opening ${files[0].name}…` : `Opening ${files.length} files…`,
          done: 0,
          total: null,
        },
      });
      deps.clearTopic(TOPIC_INPUT);
      void (async () => {
        try {
          const { selection: next, ignored } = await openSelection(files, ac.signal);
          if (loadAbort !== ac) {
            if (next.kind === 'video') next.video.close();
            return;
          }
          loadAbort = null;
          stopRun();
          const previous = selection;
          selection = next;
          if (previous?.kind === 'video') previous.video.close();
          const old = store.get().frames;
          set((s) => ({
            source: next.info,
            frames: [],
            keyframes: null,
            selected: null,
            run: null,
            setup: null,
            results: [],
            resultsEpoch: s.resultsEpoch + 1,
            outcome: null,
          }));
          closePreviews(old);
          if (ignored.length)
            deps.message(
              'warning',
              `${TOPIC_INPUT}-ignored`,
              `Ignored: ${ignored.map((f) => `${f.name} (${f.reason})`).join(' · ')}`,
            );
          else deps.clearTopic(`${TOPIC_INPUT}-ignored`);
          await resample();
        } catch (e) {
          if (isAbort(e, ac.signal)) return;
          if (loadAbort === ac) loadAbort = null;
          set({ loading: null });
          // The previous frames (if any) stay: the app keeps working with them.
          deps.message('error', TOPIC_INPUT, errorMessage(e));
        }
      })();
    },
    setSampling(form) {
      set({ sampling: form });
      if (checkSampling(form)) {
        deps.message('error', TOPIC_INPUT, checkSampling(form) ?? '');
        return;
      }
      deps.clearTopic(TOPIC_INPUT);
      if (selection?.kind === 'video' && !store.get().run) void resample();
    },
    setKeyframe(which, position) {
      const s = store.get();
      const current = effectiveKeyframes(s);
      if (!current || position < 0 || position >= s.frames.length) return;
      set({ keyframes: withKeyframe(current, which, position) });
    },
    setBaseline(form) {
      set({ baseline: form });
    },
    setSequential(on) {
      set({ sequential: on });
    },
    select(position) {
      const n = store.get().frames.length;
      if (position !== null && (position < 0 || position >= n)) return;
      if (store.get().selected !== position) set({ selected: position });
    },
    setFrustumScale(scale) {
      if (Number.isFinite(scale) && scale > 0) set({ frustumScale: scale });
    },
    setShowMotion(on) {
      set({ showMotion: on });
    },
    setResolution(resolution) {
      deps.updateResolution(resolution);
    },
    run() {
      const s = store.get();
      const app = deps.app.get();
      const keyframes = effectiveKeyframes(s);
      if (!selection || !keyframes || s.run || s.loading) return;
      const noModel = missingModel(app);
      if (noModel) {
        deps.message('error', TOPIC_RUN, noModel);
        return;
      }
      const baseline = parseBaseline(s.baseline);
      if ('error' in baseline) {
        deps.message('error', TOPIC_RUN, baseline.error);
        return;
      }
      deps.clearTopic(TOPIC_RUN);
      const resolution = app.settings.resolution;
      const requestId = deps.client.send({
        type: 'localize',
        frameNames: s.frames.map((f) => f.name),
        keyframes,
        ...(baseline.metres === null ? {} : { baseline: baseline.metres }),
        sequential: s.sequential,
        resolution,
      });
      own.add(requestId);
      server = frameServerFor(selection, s.frames);
      const L = app.model.loaded;
      set((st) => ({
        run: { ...startedRun(requestId, s.frames.length, app), elapsedMs: 0, etaMs: null },
        setup: {
          keyframes,
          sequential: s.sequential,
          baseline: baseline.metres,
          resolution,
          model: L?.label ?? 'model',
          backend: L?.backend ?? '?',
          dtype: L?.dtype ?? '?',
          frames: s.frames,
          source: s.source ?? selection!.info,
        },
        results: new Array(s.frames.length).fill(null),
        resultsEpoch: st.resultsEpoch + 1,
        outcome: null,
      }));
    },
    cancel() {
      const run = cancelledRun(store.get().run, (id) => deps.client.cancel(id));
      if (run) set({ run });
    },
  };

  function answerFrame(requestId: number, position: number): void {
    const srv = server;
    if (!srv) {
      deps.client.answerFrame({ type: 'frame-error', requestId, position, message: 'the run was stopped' });
      return;
    }
    srv.get(position).then(
      ({ payload, transfer }) => {
        if (store.get().run?.requestId !== requestId) {
          if (payload.kind === 'bitmap') payload.image.close();
          return;
        }
        deps.client.answerFrame({ type: 'frame-data', requestId, position, frame: payload }, transfer);
      },
      (e: unknown) => deps.client.answerFrame({ type: 'frame-error', requestId, position, message: errorMessage(e) }),
    );
  }

  function handleEvent(ev: WorkerEvent): boolean {
    const requestId = own.requestOf(ev);
    if (requestId === null) return false;
    const run = store.get().run;
    if (!run || requestId !== run.requestId) {
      // A late event of a run this side already dropped; a frame request gets an answer so nothing waits on it.
      if (ev.type === 'frame-request') {
        deps.client.answerFrame({
          type: 'frame-error',
          requestId,
          position: ev.position,
          message: 'the run was stopped',
        });
      }
      return true;
    }
    switch (ev.type) {
      case 'queued':
        set({ run: queuedRun(run, deps.app.get()) });
        return true;
      case 'progress':
        set({ run: progressedRun(run, ev.message) });
        return true;
      case 'frame-request':
        answerFrame(ev.requestId, ev.position);
        return true;
      case 'localized-frame': {
        const f = ev.frame;
        set((s) => {
          const results = [...s.results];
          results[f.index] = f;
          const name = s.setup?.frames[f.index]?.name ?? f.name;
          const what =
            f.role === 'query' ? `${f.database.length} views` : f.role === 'keyframe-a' ? 'keyframe A' : 'keyframe B';
          const { done, total, elapsedMs, etaMs } = ev.progress;
          return {
            results,
            run: advancedRun(s.run ?? run, `Localized ${name} (${what})`, { done, total, elapsedMs, etaMs }),
          };
        });
        return true;
      }
      case 'localize-done': {
        finishRun();
        set((s) => ({
          run: null,
          setup: s.setup
            ? { ...s.setup, model: ev.summary.model, backend: ev.summary.backend, dtype: ev.summary.dtype }
            : s.setup,
          outcome: {
            status: 'done',
            summary: ev.summary,
            elapsedMs: ev.summary.elapsedMs,
            localized: s.results.filter(Boolean).length,
          },
        }));
        return true;
      }
      case 'cancelled':
        endRun('cancelled', run);
        return true;
      case 'error': {
        const name = ev.framePosition !== undefined ? store.get().setup?.frames[ev.framePosition]?.name : undefined;
        deps.message('error', TOPIC_RUN, `Localization failed${name ? ` at ${name}` : ''}: ${ev.message}`);
        endRun('failed', run);
        return true;
      }
      default:
        return true;
    }
  }

  return {
    store,
    actions,
    handleEvent,
    onWorkerCrash() {
      const run = store.get().run;
      if (run) endRun('failed', run);
      else finishRun();
    },
  };
}
