/**
 * The pair mode's logic: turns user actions into state changes and worker requests, and the worker's events for
 * its runs into results. Views only read the stores and call these actions.
 *
 * Flow: a drop or pick -> the worker checks each image (`inspect-image`: size, format, a thumbnail; a bad file
 * gives its message and the slot keeps its previous image) -> Run sends `run` with both files and the resolution
 * (runs queue in the worker behind a model load) -> `progress` lines -> `result`: the plain result and the crops
 * the network saw land in the store together; the scene and the numbers derive from them.
 */
import type { Settings } from '../shell/settings.ts';
import { createStore, type AppState, type MessageKind, type Store } from '../shell/state.ts';
import { errorMessage } from '../../src/common/error-message.ts';
import { formatDuration } from '../ui/format.ts';
import type { InferenceClient } from '../../src/worker/client.ts';
import type { Resolution, WorkerEvent } from '../../src/worker/protocol.ts';
import { CANCELLING_TEXT, missingModel, OwnRequests, queuedText, startText } from '../shell/mode-run.ts';
import { fetchExamplePair } from './example-pair.ts';
import { initialPairState, withoutRun, type ImageSlot, type PairModeState, type ResultPhoto } from './state.ts';

export interface PairActions {
  /** Put files into slot `index` (a second file goes into the other slot). */
  setImages(index: 0 | 1, files: File[]): void;
  swapImages(): void;
  useExamplePair(): void;
  setResolution(resolution: Resolution): void;
  setFrustumScale(scale: number): void;
  run(): void;
  /** Run the pair on the loaded int8 model and on its fp32 weights, and show the differences. */
  compareWithFp32(): void;
  cancelRun(): void;
}

export interface PairModeDeps {
  app: Store<AppState>;
  client: Pick<InferenceClient, 'send' | 'cancel' | 'inspect' | 'crossAttention'>;
  message(kind: MessageKind, topic: string, text: string): void;
  clearTopic(topic: string): void;
  /** Resolution and frustum size are settings (they persist and the video mode's resolution is the same one). */
  updateSettings(patch: Partial<Settings>): void;
  /** The example photos (default: fetched from public/examples). */
  examplePair?: () => Promise<File[]>;
}

export interface PairModeController {
  store: Store<PairModeState>;
  actions: PairActions;
  /** Handles a worker event if it belongs to a pair run; returns whether it did. */
  handleEvent(event: WorkerEvent): boolean;
  /** The worker died (and was restarted): the queued and running pair runs are gone. */
  onWorkerCrash(): void;
  /** Cross-attention maps of a finished pair (see InferenceClient.crossAttention): the probe graph only. */
  crossAttention: InferenceClient['crossAttention'];
}

/** Long side of the thumbnails made in the worker. */
export const PREVIEW_SIZE = 480;

const imageTopic = (index: number): string => `image-${index}`;

export function createPairMode(deps: PairModeDeps): PairModeController {
  const store = createStore<PairModeState>(initialPairState());
  const { set } = store;
  /** Bumped per slot on every pick and swap: an inspection answered after a newer pick is dropped. */
  const slotToken: [number, number] = [0, 0];
  let imageKey = 0;
  /** Every run this mode sent: their late events are this mode's (dropped here), never the shell's. */
  const own = new OwnRequests();
  /** The photos each active run was sent with, until its result arrives. */
  const runPhotos = new Map<number, [ResultPhoto, ResultPhoto]>();

  const setBusy = (index: 0 | 1, busy: boolean): void =>
    set((s) => {
      const imageBusy: [boolean, boolean] = [...s.imageBusy];
      imageBusy[index] = busy;
      return { imageBusy };
    });

  function setSlot(index: 0 | 1, file: File): void {
    const token = ++slotToken[index];
    setBusy(index, true);
    deps.client
      .inspect(file, PREVIEW_SIZE)
      .then(
        (info) => {
          if (token !== slotToken[index]) {
            info.preview.close();
            return;
          }
          const slot: ImageSlot = {
            key: ++imageKey,
            file,
            name: file.name,
            width: info.width,
            height: info.height,
            format: info.format,
            preview: info.preview,
          };
          const images: PairModeState['images'] = [...store.get().images];
          const old = images[index];
          images[index] = slot;
          set({ images });
          if (old && !images.includes(old)) old.preview.close();
          deps.clearTopic(imageTopic(index));
        },
        (e: unknown) => {
          if (token !== slotToken[index]) return;
          deps.message('error', imageTopic(index), `Image ${index + 1}: ${errorMessage(e)}`);
        },
      )
      .finally(() => {
        if (token === slotToken[index]) setBusy(index, false);
      });
  }

  const actions: PairActions = {
    setImages(index, files) {
      if (files.length > 2)
        deps.message('warning', 'images', `${files.length} files were dropped; the first two are used.`);
      files.slice(0, 2).forEach((f, i) => setSlot((i === 0 ? index : 1 - index) as 0 | 1, f));
    },
    swapImages() {
      slotToken[0]++;
      slotToken[1]++;
      set((s) => ({ images: [s.images[1], s.images[0]], imageBusy: [false, false] }));
    },
    useExamplePair() {
      (deps.examplePair ?? fetchExamplePair)().then(
        (files) => actions.setImages(0, files),
        (e: unknown) => deps.message('error', 'images', `The example pair could not be loaded: ${errorMessage(e)}`),
      );
    },
    setResolution(resolution) {
      deps.updateSettings({ resolution });
    },
    setFrustumScale(scale) {
      if (Number.isFinite(scale) && scale > 0) deps.updateSettings({ frustumScale: scale });
    },
    run() {
      runPair(false);
    },
    compareWithFp32() {
      runPair(true);
    },
    cancelRun() {
      const active = store.get().run.active;
      for (const id of active) deps.client.cancel(id);
      if (active.length) set((s) => ({ run: { ...s.run, stageText: CANCELLING_TEXT } }));
    },
  };

  function runPair(compareWithFp32: boolean): void {
    const [a, b] = store.get().images;
    if (!a || !b) return;
    const app = deps.app.get();
    const noModel = missingModel(app);
    if (noModel) {
      deps.message('error', 'run', noModel);
      return;
    }
    const requestId = deps.client.send({
      type: 'run',
      images: [
        { kind: 'file', file: a.file },
        { kind: 'file', file: b.file },
      ],
      resolution: app.settings.resolution,
      ...(compareWithFp32 ? { compareWithFp32 } : {}),
    });
    own.add(requestId);
    const photo = (x: typeof a): ResultPhoto => ({ file: x.file, name: x.name, width: x.width, height: x.height });
    runPhotos.set(requestId, [photo(a), photo(b)]);
    set((s) => ({
      run: {
        active: [...s.run.active, requestId],
        current: s.run.current ?? requestId,
        stageText: s.run.active.length ? s.run.stageText : startText(app),
      },
    }));
    for (const topic of ['run', imageTopic(0), imageTopic(1)]) deps.clearTopic(topic);
  }

  function handleEvent(ev: WorkerEvent): boolean {
    const id = own.requestOf(ev);
    if (id === null) return false;
    const finished = handleOwnEvent(ev, id);
    if (!store.get().run.active.includes(id)) runPhotos.delete(id);
    return finished;
  }

  function handleOwnEvent(ev: WorkerEvent, id: number): boolean {
    const run = store.get().run;
    // A late event of a run already finished (or lost in a worker crash) changes nothing.
    if (!run.active.includes(id)) {
      if (ev.type === 'result') for (const b of ev.previews) b.close();
      return true;
    }
    switch (ev.type) {
      case 'queued':
        if (id === run.active[0]) set({ run: { ...run, stageText: queuedText(deps.app.get()) } });
        return true;
      case 'progress':
        set({ run: { ...run, current: id, stageText: ev.message } });
        return true;
      case 'result': {
        const oldCrops = store.get().resultCrops;
        const photos = runPhotos.get(id) ?? null;
        set((s) => ({
          result: ev.result,
          resultCrops: ev.previews,
          resultPhotos: photos,
          run: { ...withoutRun(s.run, id), stageText: `Done in ${formatDuration(ev.result.timingsMs.total)}` },
        }));
        if (oldCrops) for (const b of oldCrops) b.close();
        deps.clearTopic('run');
        return true;
      }
      case 'cancelled':
        set((s) => {
          const next = withoutRun(s.run, id);
          return { run: { ...next, stageText: next.active.length ? s.run.stageText : 'Run cancelled' } };
        });
        return true;
      case 'error': {
        if (ev.code === 'no-model') deps.app.set((s) => ({ model: { ...s.model, loaded: null } }));
        const about = ev.imageIndex;
        const text = `${about !== undefined ? `Image ${about + 1}: ` : 'Run failed: '}${ev.message}`;
        set((s) => ({ run: { ...withoutRun(s.run, id), stageText: text, failed: true } }));
        deps.message('error', about !== undefined ? imageTopic(about) : 'run', text);
        return true;
      }
      case 'model-loaded':
      case 'model-unloaded':
        return false; // a compare run swaps the model: the shell's model card follows
      default:
        return true;
    }
  }

  return {
    store,
    actions,
    handleEvent,
    onWorkerCrash() {
      runPhotos.clear();
      set({ run: { active: [], current: null, stageText: null } });
    },
    crossAttention: (runId, blocks) => deps.client.crossAttention(runId, blocks),
  };
}
