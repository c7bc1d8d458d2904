/**
 * web/shell/controller.ts with a fake worker client and storage: `ready` asks for the cache; a complete cached
 * copy of the chosen model is loaded at start (once); a load's progress, result (its training resolution becomes
 * the setting, saved), cancel and failure become state and messages; a backend change under a loaded model says
 * when it applies; errors outside any request become messages; a worker crash forgets the model.
 */
import { describe, expect, it } from 'vitest';
import { createShell } from '../../../web/shell/controller.ts';
import { parseSettings, SETTINGS_KEY } from '../../../web/shell/settings.ts';
import { createStore, initialState, type AppState } from '../../../web/shell/state.ts';
import type { ClientRequest } from '../../../src/worker/client.ts';
import type { Capabilities, LoadedModelInfo } from '../../../src/worker/protocol.ts';

function setup() {
  const store = createStore<AppState>(initialState(parseSettings(null)));
  const sent: Array<ClientRequest & { requestId: number }> = [];
  const cancelled: number[] = [];
  const saved = new Map<string, string>();
  let nextId = 1;
  const client = {
    send(req: ClientRequest): number {
      const requestId = nextId++;
      sent.push({ ...req, requestId });
      return requestId;
    },
    cancel(id: number) {
      cancelled.push(id);
    },
  };
  const storage = { getItem: (k: string) => saved.get(k) ?? null, setItem: (k: string, v: string) => saved.set(k, v) };
  let persisted = 0;
  const shell = createShell({ store, client, storage, persistStorage: () => persisted++ });
  return {
    store,
    shell,
    sent,
    cancelled,
    savedSettings: () => JSON.parse(saved.get(SETTINGS_KEY) ?? 'null') as Record<string, unknown> | null,
    persisted: () => persisted,
    messages: () => store.get().messages.map((m) => [m.kind, m.topic, m.text]),
  };
}

const info = (patch: Partial<LoadedModelInfo> = {}): LoadedModelInfo =>
  ({ label: 'Reloc3r-512', backend: 'wasm', dtype: 'fp32', imageSize: 512, notices: [], ...patch }) as LoadedModelInfo;

const cacheEvent = (complete: boolean) => ({
  type: 'cache' as const,
  requestId: 0,
  kind: 'OPFS',
  entries: [{ model: 'Reloc3r-224', bytes: 1, complete }],
  usage: 10,
  quota: 100,
});

describe('shell controller', () => {
  it('keeps the token caches the worker reports; Remove and Clear all ask for exactly that entry or all', () => {
    const t = setup();
    const entries = [
      {
        id: 'ab'.repeat(16),
        database: 'office-db',
        model: 'small',
        resolution: 224,
        dtype: 'fp32',
        backend: 'wasm',
        images: 8,
        bytes: 4_800_000,
        updatedAt: null,
      },
    ];
    t.shell.handleEvent({ type: 'token-caches', requestId: 3, location: 'opfs', reason: null, entries });
    expect(t.store.get().tokenCaches).toEqual({ location: 'opfs', reason: null, entries });
    t.shell.actions.removeTokenCache('ab'.repeat(16));
    t.shell.actions.removeTokenCache();
    expect(t.sent.map(({ requestId: _, ...r }) => r)).toEqual([
      { type: 'token-cache-clear', id: 'ab'.repeat(16) },
      { type: 'token-cache-clear' },
    ]);
  });

  it('ready asks for the cache; a complete cached copy of the chosen model loads at start, once', () => {
    const t = setup();
    t.shell.handleEvent({ type: 'ready', capabilities: { wasmThreads: 1 } as Capabilities });
    expect(t.store.get().capabilities).toEqual({ wasmThreads: 1 });
    expect(t.sent.map((r) => r.type)).toEqual(['cache-info', 'token-cache-info']);
    t.sent.splice(1, 1);
    t.shell.handleEvent(cacheEvent(true));
    expect(t.store.get().cache).toEqual({ kind: 'OPFS', entries: cacheEvent(true).entries, usage: 10, quota: 100 });
    expect(t.sent[1]).toMatchObject({
      type: 'load-model',
      source: { kind: 'catalog', model: 'Reloc3r-224' },
      backend: 'auto',
      dtype: 'fp32',
    });
    expect(t.store.get().model.loading).toMatchObject({ label: 'Reloc3r-224', stageText: 'Preparing Reloc3r-224…' });
    expect(t.persisted()).toBe(1);
    t.shell.handleEvent(cacheEvent(true));
    expect(t.sent).toHaveLength(2);
  });

  it('an incomplete cached copy is not loaded', () => {
    const t = setup();
    t.shell.handleEvent(cacheEvent(false));
    expect(t.sent).toHaveLength(0);
  });

  it('a load: progress, then the model; its training resolution becomes the setting and is saved', () => {
    const t = setup();
    t.shell.actions.loadCatalogModel('Reloc3r-512');
    const id = t.sent[0].requestId;
    t.shell.handleEvent({ type: 'queued', requestId: id, position: 1 });
    expect(t.store.get().model.loading?.queued).toBe(true);
    t.shell.handleEvent({ type: 'progress', requestId: id, stage: 'sessions', message: 'Creating the sessions…' });
    expect(t.store.get().model.loading).toMatchObject({
      queued: false,
      stage: 'sessions',
      stageText: 'Creating the sessions…',
    });
    t.shell.actions.loadCatalogModel('Reloc3r-224'); // ignored while one loads
    expect(t.sent).toHaveLength(1);
    t.shell.handleEvent({ type: 'model-loaded', requestId: id, info: info({ notices: ['legacy .pth'] }) });
    expect(t.store.get().model).toEqual({ loaded: info({ notices: ['legacy .pth'] }), loading: null });
    expect(t.store.get().settings.resolution).toBe(512);
    expect(t.savedSettings()).toMatchObject({ resolution: 512 });
    expect(t.messages()).toEqual([['info', 'model', 'legacy .pth']]);
    expect(t.sent.at(-1)?.type).toBe('cache-info');

    t.shell.actions.updateSettings({ backend: 'wasm' });
    expect(t.savedSettings()).toMatchObject({ backend: 'wasm' });
    expect(t.messages().at(-1)).toEqual([
      'info',
      'settings',
      'Backend and precision apply the next time a model is loaded (press Reload).',
    ]);
  });

  it('a local checkpoint: the choice becomes "local"; a failed load says why', () => {
    const t = setup();
    const files = [new File(['x'], 'model.safetensors'), new File(['{}'], 'config.json')];
    t.shell.actions.openLocalCheckpoint(files);
    expect(t.store.get().settings.modelChoice).toBe('local');
    expect(t.savedSettings()).toMatchObject({ modelChoice: 'local' });
    expect(t.store.get().model.loading?.label).toBe('model.safetensors + config.json');
    const id = t.sent[0].requestId;
    t.shell.handleEvent({ type: 'error', requestId: id, code: 'model-load', message: 'not a checkpoint' });
    expect(t.store.get().model.loading).toBeNull();
    expect(t.messages()).toEqual([['error', 'model', 'Could not load the model: not a checkpoint']]);
  });

  it('a cancelled load keeps the partial download and says so', () => {
    const t = setup();
    t.shell.actions.loadCatalogModel('Reloc3r-224');
    const id = t.sent[0].requestId;
    t.shell.actions.cancelModelLoad();
    expect(t.cancelled).toEqual([id]);
    t.shell.handleEvent({ type: 'cancelled', requestId: id, wasRunning: true });
    expect(t.store.get().model.loading).toBeNull();
    expect(t.messages()).toEqual([
      ['info', 'model', 'Model loading cancelled. A partial download is kept and resumes next time.'],
    ]);
  });

  it('errors outside a load become messages; a worker crash forgets the model', () => {
    const t = setup();
    t.store.set({ model: { loaded: info(), loading: null } });
    t.shell.handleEvent({ type: 'error', requestId: null, code: 'internal', message: 'worker error: boom' });
    t.shell.handleEvent({ type: 'error', requestId: 7, code: 'cache', message: 'quota exceeded' });
    expect(t.messages()).toEqual([
      ['error', 'worker', 'worker error: boom'],
      ['error', 'cache', 'Weights cache: quota exceeded'],
    ]);
    t.shell.onWorkerCrash('the inference worker failed: out of memory');
    expect(t.store.get().model).toEqual({ loaded: null, loading: null });
    expect(t.messages().at(-1)).toEqual([
      'error',
      'worker',
      'the inference worker failed: out of memory. It was restarted: load the model again.',
    ]);
  });
});
