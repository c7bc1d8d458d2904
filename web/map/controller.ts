/**
 * The map mode's logic: a posed database folder (read in the page by src/database: it is only small text and
 * binary model files) and query photos (checked in the worker: size, decodability, a thumbnail) -> Run sends a
 * `visloc` request with the Files; every `visloc-query` result lands in `results` as it arrives. Views only read
 * the store and call these actions; a bad input keeps what was loaded before.
 */
import { DatabaseError, IMAGE_FILE } from '../../src/database/posed-database.ts';
import { readPosedDatabase } from '../../src/database/read-posed-database.ts';
import type { AppState, MessageKind, Store } from '../shell/state.ts';
import { createStore } from '../shell/state.ts';
import { ImageInspectError, type InferenceClient } from '../../src/worker/client.ts';
import type { WorkerEvent } from '../../src/worker/protocol.ts';
import type { FolderFiles } from './folder-files.ts';
import { initialMapState, parseTop, type MapModeState, type MapQueryItem } from './state.ts';
import {
  advancedRun,
  cancelledRun,
  missingModel,
  OwnRequests,
  progressedRun,
  queuedRun,
  startedRun,
} from '../shell/mode-run.ts';

export interface MapActions {
  openDatabase(folder: Promise<FolderFiles> | FolderFiles): void;
  openQueries(files: File[]): void;
  setRetrieval(kind: 'tokens' | 'all'): void;
  setTop(text: string): void;
  setRobust(on: boolean): void;
  setFrustumScale(scale: number): void;
  /** Explain this query (a localized one; null: none). Display only: nothing runs. */
  select(index: number | null): void;
  setShowRays(on: boolean): void;
  setResolution(resolution: 224 | 512): void;
  run(): void;
  cancel(): void;
}

export interface MapModeDeps {
  app: Store<AppState>;
  client: Pick<InferenceClient, 'send' | 'cancel' | 'inspect'>;
  message(kind: MessageKind, topic: string, text: string): void;
  clearTopic(topic: string): void;
  updateResolution(resolution: 224 | 512): void;
  /** Asks the worker for the token caches again (Settings lists them). */
  refreshTokenCaches(): void;
}

export interface MapModeController {
  store: Store<MapModeState>;
  actions: MapActions;
  /** Query thumbnails by position (ImageBitmaps owned here). */
  thumbnails(): readonly (ImageBitmap | null)[];
  handleEvent(event: WorkerEvent): boolean;
  onWorkerCrash(): void;
}

export const TOPIC_MAP_INPUT = 'map-input';
export const TOPIC_MAP_RUN = 'map-run';
export const TOPIC_MAP_TOKEN_CACHE = 'map-token-cache';
const PREVIEW = 160;

const messageOf = (e: unknown): string =>
  e instanceof ImageInspectError || e instanceof Error ? e.message : String(e);

export function createMapMode(deps: MapModeDeps): MapModeController {
  const store = createStore<MapModeState>(initialMapState());
  const { set } = store;
  let dbFiles: File[] = [];
  let queryFiles: File[] = [];
  let previews: (ImageBitmap | null)[] = [];
  const own = new OwnRequests();

  const actions: MapActions = {
    openDatabase(folderArg) {
      set({ loading: 'Reading the database…' });
      deps.clearTopic(TOPIC_MAP_INPUT);
      void (async () => {
        try {
          const folder = await folderArg;
          const db = await readPosedDatabase(folder);
          const files = db.images.map((im) => folder.file(im.file));
          const key = files.map((f, i) => `${db.images[i].name}:${f.size}:${f.lastModified}`).join('|');
          dbFiles = files;
          set({
            loading: null,
            database: {
              name: db.name,
              format: db.format,
              images: db.images.map((im) => ({ name: im.name, camToWorld: im.camToWorld })),
              notes: db.notes,
              key,
            },
          });
          if (db.notes.length) deps.message('warning', `${TOPIC_MAP_INPUT}-notes`, `Database: ${db.notes.join(' · ')}`);
          else deps.clearTopic(`${TOPIC_MAP_INPUT}-notes`);
        } catch (e) {
          set({ loading: null });
          const text = e instanceof DatabaseError ? e.message : `the database could not be read: ${messageOf(e)}`;
          deps.message(
            'error',
            TOPIC_MAP_INPUT,
            `${text.charAt(0).toUpperCase()}${text.slice(1)}. The previous database (if any) is kept.`,
          );
        }
      })();
    },
    openQueries(files) {
      const images = files.filter((f) => IMAGE_FILE.test(f.name));
      const ignored = files.filter((f) => !IMAGE_FILE.test(f.name)).map((f) => f.name);
      if (images.length === 0) {
        deps.message(
          'error',
          TOPIC_MAP_INPUT,
          `No query photos among ${files.map((f) => f.name).join(', ') || 'the files'} (JPEG, PNG, WebP, AVIF, GIF).`,
        );
        return;
      }
      set({ loading: `Checking ${images.length} query photo${images.length > 1 ? 's' : ''}…` });
      void (async () => {
        const kept: File[] = [];
        const items: MapQueryItem[] = [];
        const thumbs: ImageBitmap[] = [];
        const rejected: string[] = [];
        for (const f of images) {
          try {
            const info = await deps.client.inspect(f, PREVIEW);
            kept.push(f);
            items.push({ name: f.name, width: info.width, height: info.height });
            thumbs.push(info.preview);
          } catch (e) {
            rejected.push(messageOf(e));
          }
        }
        set({ loading: null });
        if (kept.length === 0) {
          deps.message('error', TOPIC_MAP_INPUT, `None of the photos can be read: ${rejected.join(' · ')}`);
          for (const t of thumbs) t.close();
          return;
        }
        for (const p of previews) p?.close();
        previews = thumbs;
        queryFiles = kept;
        set({ queries: items });
        const left = [...rejected, ...ignored.map((n) => `${n} (not an image)`)];
        if (left.length) deps.message('warning', `${TOPIC_MAP_INPUT}-rejected`, `Left out: ${left.join(' · ')}`);
        else deps.clearTopic(`${TOPIC_MAP_INPUT}-rejected`);
      })();
    },
    setRetrieval(kind) {
      set({ retrieval: kind });
    },
    setTop(text) {
      set({ top: text });
    },
    setRobust(on) {
      set({ robust: on });
    },
    setFrustumScale(scale) {
      if (Number.isFinite(scale) && scale > 0) set({ frustumScale: scale });
    },
    select(index) {
      if (index !== null && !store.get().results[index]) return;
      if (store.get().selected !== index) set({ selected: index });
    },
    setShowRays(on) {
      set({ showRays: on });
    },
    setResolution(resolution) {
      deps.updateResolution(resolution);
    },
    run() {
      const s = store.get();
      const app = deps.app.get();
      if (s.run || s.loading) return;
      if (!s.database) return deps.message('error', TOPIC_MAP_RUN, 'Open a posed database folder first.');
      if (s.queries.length === 0) return deps.message('error', TOPIC_MAP_RUN, 'Add query photos first.');
      const noModel = missingModel(app);
      if (noModel) return deps.message('error', TOPIC_MAP_RUN, noModel);
      let retrieval: { kind: 'tokens'; top: number } | { kind: 'all' } = { kind: 'all' };
      if (s.retrieval === 'tokens') {
        const k = parseTop(s.top, s.database.images.length);
        if ('error' in k) return deps.message('error', TOPIC_MAP_RUN, k.error);
        retrieval = { kind: 'tokens', top: k.top };
      }
      deps.clearTopic(TOPIC_MAP_RUN);
      const database = s.database;
      const requestId = deps.client.send({
        type: 'visloc',
        database: database.images.map((im, i) => ({ name: im.name, file: dbFiles[i], camToWorld: im.camToWorld })),
        databaseKey: database.key,
        databaseName: database.name,
        queries: s.queries.map((q, i) => ({ name: q.name, file: queryFiles[i] })),
        retrieval,
        robust: s.robust,
        resolution: app.settings.resolution,
      });
      own.add(requestId);
      set({
        run: startedRun(requestId, s.queries.length, app),
        results: new Array(s.queries.length).fill(null),
        resultsFor: { database, queries: s.queries },
        outcome: null,
        selected: null,
      });
    },
    cancel() {
      const run = cancelledRun(store.get().run, (id) => deps.client.cancel(id));
      if (run) set({ run });
    },
  };

  function handleEvent(ev: WorkerEvent): boolean {
    const requestId = own.requestOf(ev);
    if (requestId === null) return false;
    const run = store.get().run;
    if (!run || requestId !== run.requestId) return true;
    const end = (
      status: 'done' | 'cancelled' | 'failed',
      summary = null as Extract<WorkerEvent, { type: 'visloc-done' }>['summary'] | null,
    ) => set({ run: null, outcome: { status, summary } });
    switch (ev.type) {
      case 'queued':
        set({ run: queuedRun(run, deps.app.get()) });
        return true;
      case 'progress':
        set({ run: progressedRun(run, ev.message) });
        return true;
      case 'visloc-query': {
        const results = [...store.get().results];
        results[ev.result.index] = ev.result;
        const text = `Localized ${ev.result.name} (${ev.done} of ${ev.total})`;
        set({ results, run: advancedRun(run, text, { done: ev.done }) });
        return true;
      }
      case 'visloc-done': {
        end('done', ev.summary);
        const warning = ev.summary.tokenCache?.warning;
        if (warning) deps.message('warning', TOPIC_MAP_TOKEN_CACHE, `Token cache: ${warning}`);
        else deps.clearTopic(TOPIC_MAP_TOKEN_CACHE);
        deps.refreshTokenCaches();
        return true;
      }
      case 'cancelled':
        end('cancelled');
        deps.refreshTokenCaches();
        return true;
      case 'error':
        deps.message('error', TOPIC_MAP_RUN, `Localization failed: ${ev.message}`);
        end('failed');
        return true;
      default:
        return true;
    }
  }

  return {
    store,
    actions,
    thumbnails: () => previews,
    handleEvent,
    onWorkerCrash() {
      if (store.get().run) set({ run: null, outcome: { status: 'failed', summary: null } });
    },
  };
}
