/**
 * The shell's logic, shared by both modes: settings, model loading (catalog download or local files), the weights
 * cache, messages, and the worker's events that are not a mode's (ready, cache, model loads, errors outside any
 * request). A model chosen last time is loaded at start when the cache holds it complete.
 */
import { isModelId, type ModelId } from '../../src/weights/catalog.ts';
import type { InferenceClient } from '../../src/worker/client.ts';
import type { WorkerEvent } from '../../src/worker/protocol.ts';
import type { ShellActions } from './actions.ts';
import { saveSettings, type Settings, type StorageLike } from './settings.ts';
import { withMessage, withoutTopic, type AppState, type MessageKind, type ModelLoading, type Store } from './state.ts';

export interface ShellDeps {
  store: Store<AppState>;
  client: Pick<InferenceClient, 'send' | 'cancel'>;
  /** Where settings persist (null: not persisted, e.g. storage blocked). */
  storage: StorageLike | null;
  /** Asks the browser to keep the weights cache (default: navigator.storage.persist). */
  persistStorage?: () => void;
}

export interface ShellController {
  actions: ShellActions;
  message(kind: MessageKind, topic: string, text: string): void;
  clearTopic(topic: string): void;
  /** Handles a worker event no mode claimed. */
  handleEvent(event: WorkerEvent): void;
  /** The worker died (and was restarted without a model). */
  onWorkerCrash(text: string): void;
}

const persistBrowserStorage = (): void => void navigator.storage?.persist?.().catch(() => false);

export function createShell(deps: ShellDeps): ShellController {
  const { store, client, storage } = deps;
  const set = store.set;
  let autoLoadPending = true;

  const message = (kind: MessageKind, topic: string, text: string): void =>
    set((s) => ({ messages: withMessage(s.messages, kind, topic, text) }));
  const clearTopic = (topic: string): void => set((s) => ({ messages: withoutTopic(s.messages, topic) }));

  function startLoad(loading: Omit<ModelLoading, 'stage' | 'download' | 'queued'>, patch: Partial<AppState>): void {
    set((s) => ({
      ...patch,
      model: { ...s.model, loading: { ...loading, stage: null, download: null, queued: false } },
      messages: withoutTopic(s.messages, 'model'),
    }));
  }

  const actions: ShellActions = {
    updateSettings(patch) {
      const before = store.get().settings;
      const settings = { ...before, ...patch };
      set({ settings });
      saveSettings(storage, settings);
      const changed = (k: 'backend' | 'dtype'): boolean => patch[k] !== undefined && patch[k] !== before[k];
      if (store.get().model.loaded && (changed('backend') || changed('dtype'))) {
        message('info', 'settings', 'Backend and precision apply the next time a model is loaded (press Reload).');
      }
    },
    loadCatalogModel(model: ModelId) {
      const s = store.get();
      if (s.model.loading) return;
      const requestId = client.send({
        type: 'load-model',
        source: { kind: 'catalog', model, server: s.settings.server },
        backend: s.settings.backend,
        dtype: s.settings.dtype,
      });
      startLoad({ requestId, label: model, stageText: `Preparing ${model}…` }, {});
      (deps.persistStorage ?? persistBrowserStorage)();
    },
    openLocalCheckpoint(files) {
      const s = store.get();
      if (s.model.loading) return;
      const requestId = client.send({
        type: 'load-model',
        source: { kind: 'files', files },
        backend: s.settings.backend,
        dtype: s.settings.dtype,
      });
      const settings: Settings = { ...s.settings, modelChoice: 'local' };
      saveSettings(storage, settings);
      startLoad(
        { requestId, label: files.map((f) => f.name).join(' + '), stageText: 'Opening the checkpoint…' },
        { settings },
      );
    },
    cancelModelLoad() {
      const id = store.get().model.loading?.requestId;
      if (id !== undefined) client.cancel(id);
    },
    removeCached(model) {
      client.send({ type: 'cache-remove', model });
    },
    refreshCache() {
      client.send({ type: 'cache-info' });
    },
    removeTokenCache(id) {
      client.send(id === undefined ? { type: 'token-cache-clear' } : { type: 'token-cache-clear', id });
    },
    refreshTokenCaches() {
      client.send({ type: 'token-cache-info' });
    },
    dismissMessage(id) {
      set((s) => ({ messages: s.messages.filter((m) => m.id !== id) }));
    },
  };

  function handleEvent(ev: WorkerEvent): void {
    const s = store.get();
    const isLoad = 'requestId' in ev && ev.requestId !== null && s.model.loading?.requestId === ev.requestId;
    switch (ev.type) {
      case 'ready':
        set({ capabilities: ev.capabilities });
        client.send({ type: 'cache-info' });
        client.send({ type: 'token-cache-info' });
        return;
      case 'token-caches':
        set({ tokenCaches: { location: ev.location, reason: ev.reason, entries: ev.entries } });
        return;
      case 'cache': {
        set({ cache: { kind: ev.kind, entries: ev.entries, usage: ev.usage, quota: ev.quota } });
        if (!autoLoadPending) return;
        autoLoadPending = false;
        const choice = store.get().settings.modelChoice;
        const cached = ev.entries.some((e) => e.model === choice && e.complete);
        if (isModelId(choice) && cached && !store.get().model.loading) actions.loadCatalogModel(choice);
        return;
      }
      case 'queued':
        if (isLoad && s.model.loading) set({ model: { ...s.model, loading: { ...s.model.loading, queued: true } } });
        return;
      case 'progress':
        if (isLoad && s.model.loading) {
          const loading = s.model.loading;
          set({
            model: {
              ...s.model,
              loading: {
                ...loading,
                queued: false,
                stage: ev.stage,
                stageText: ev.message,
                download: ev.download ?? (ev.stage === 'download' ? loading.download : null),
              },
            },
          });
        }
        return;
      case 'model-loaded': {
        const info = ev.info;
        const patch: Partial<Settings> = {};
        if (info.imageSize && info.imageSize !== s.settings.resolution) patch.resolution = info.imageSize;
        set((st) => {
          let messages = withoutTopic(st.messages, 'model');
          // The backend/dtype fallback reason is shown in the model card; notices (legacy .pth, default config) here.
          if (info.notices.length) messages = withMessage(messages, 'info', 'model', info.notices.join(' · '));
          return {
            model: { loaded: info, loading: isLoad ? null : st.model.loading },
            settings: { ...st.settings, ...patch },
            messages,
          };
        });
        if (Object.keys(patch).length) saveSettings(storage, store.get().settings);
        client.send({ type: 'cache-info' });
        return;
      }
      case 'model-unloaded':
        set({ model: { ...s.model, loaded: null } });
        return;
      case 'cancelled':
        if (!isLoad) return;
        set((st) => ({
          model: { ...st.model, loading: null },
          messages: withMessage(
            st.messages,
            'info',
            'model',
            'Model loading cancelled. A partial download is kept and resumes next time.',
          ),
        }));
        client.send({ type: 'cache-info' });
        return;
      case 'error':
        if (isLoad) {
          set((st) => ({
            model: { loaded: ev.code === 'no-model' ? null : st.model.loaded, loading: null },
            messages: withMessage(st.messages, 'error', 'model', `Could not load the model: ${ev.message}`),
          }));
          client.send({ type: 'cache-info' });
        } else if (ev.code === 'cache') {
          message('error', 'cache', `Weights cache: ${ev.message}`);
        } else {
          message('error', 'worker', ev.message);
        }
        return;
      default:
        return;
    }
  }

  return {
    actions,
    message,
    clearTopic,
    handleEvent,
    onWorkerCrash(text) {
      set((s) => ({
        model: { loaded: null, loading: null },
        messages: withMessage(s.messages, 'error', 'worker', `${text}. It was restarted: load the model again.`),
      }));
    },
  };
}
