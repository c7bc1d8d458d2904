/**
 * web/map/controller.ts with a fake worker client: a poses-JSON folder becomes the database and query photos are
 * checked by the worker; Run refuses without a model, then sends `visloc` with the files, K and the resolution;
 * the run says it waits for the model, follows the worker's progress, fills results by query index, keeps saying
 * "Cancelling…" after Cancel while late results still land, and ends as cancelled; events of other requests are
 * left to the other modes and the shell.
 */
import { describe, expect, it } from 'vitest';
import { writePosesJson } from '../../../src/geometry/formats/poses-json.ts';
import type { ClientRequest } from '../../../src/worker/client.ts';
import type { LoadedModelInfo, LocalizedQueryData, WorkerEvent } from '../../../src/worker/protocol.ts';
import { createMapMode, TOPIC_MAP_RUN } from '../../../web/map/controller.ts';
import { folderFromEntries } from '../../../web/map/folder-files.ts';
import { parseSettings } from '../../../web/shell/settings.ts';
import { createStore, initialState, withMessage, withoutTopic, type AppState } from '../../../web/shell/state.ts';

const png = (name: string): File => new File([new Uint8Array(8)], name, { type: 'image/png' });
const at = (x: number): number[][] => [
  [1, 0, 0, x],
  [0, 1, 0, 0],
  [0, 0, 1, 0],
  [0, 0, 0, 1],
];

function setup() {
  const app = createStore<AppState>(initialState(parseSettings(null)));
  const sent: Array<ClientRequest & { requestId: number }> = [];
  const cancelled: number[] = [];
  let nextId = 200;
  const client = {
    send(req: ClientRequest): number {
      sent.push({ ...req, requestId: nextId });
      return nextId++;
    },
    cancel(id: number) {
      cancelled.push(id);
    },
    inspect(file: File) {
      return Promise.resolve({
        type: 'image-info' as const,
        requestId: 0,
        name: file.name,
        width: 640,
        height: 480,
        format: 'png',
        preview: { close() {} } as unknown as ImageBitmap,
      });
    },
  };
  const message = (kind: 'error' | 'warning' | 'info', topic: string, text: string): void =>
    app.set((s) => ({ messages: withMessage(s.messages, kind, topic, text) }));
  const clearTopic = (topic: string): void => app.set((s) => ({ messages: withoutTopic(s.messages, topic) }));
  const map = createMapMode({
    app,
    client,
    message,
    clearTopic,
    updateResolution: () => undefined,
    refreshTokenCaches: () => undefined,
  });
  return { app, map, sent, cancelled, runMessage: () => app.get().messages.find((m) => m.topic === TOPIC_MAP_RUN) };
}

async function until(check: () => boolean): Promise<void> {
  for (let i = 0; i < 100 && !check(); i++) await new Promise((r) => setTimeout(r, 0));
  expect(check()).toBe(true);
}

const query = (index: number, name: string) => ({ index, name }) as unknown as LocalizedQueryData;

describe('map mode controller', () => {
  it('runs visloc with the database and queries; progress, results, cancel and the end follow the worker', async () => {
    const t = setup();
    const poses = writePosesJson({
      frames: ['d0.png', 'd1.png', 'd2.png'].map((name, i) => ({ name, camToWorld: at(i) })),
    });
    const folder = folderFromEntries('db', [
      { path: 'poses.json', file: new File([poses], 'poses.json') },
      ...['d0.png', 'd1.png', 'd2.png'].map((n) => ({ path: n, file: png(n) })),
    ]);
    t.map.actions.openDatabase(folder);
    await until(() => t.map.store.get().database !== null);
    t.map.actions.openQueries([png('q0.png'), png('q1.png')]);
    await until(() => t.map.store.get().queries.length === 2);
    t.map.actions.setTop('2');

    t.map.actions.run();
    expect(t.sent).toHaveLength(0);
    expect(t.runMessage()?.text).toBe('Load a model first (Model, above).');

    t.app.set({
      model: {
        loaded: null,
        loading: { requestId: 1, label: 'm', stage: null, stageText: '', download: null, queued: false },
      },
    });
    t.map.actions.run();
    expect(t.runMessage()).toBeUndefined();
    expect(t.sent).toHaveLength(1);
    const req = t.sent[0];
    if (req.type !== 'visloc') throw new Error(`sent ${req.type}`);
    expect(req.database.map((d) => d.name)).toEqual(['d0.png', 'd1.png', 'd2.png']);
    expect(req.queries.map((q) => q.file.name)).toEqual(['q0.png', 'q1.png']);
    expect(req.retrieval).toEqual({ kind: 'tokens', top: 2 });
    const id = req.requestId;
    expect(t.map.store.get().run).toEqual({
      requestId: id,
      status: 'queued',
      stageText: 'Waiting for the model to load…',
      done: 0,
      total: 2,
    });

    const handle = (ev: WorkerEvent) => t.map.handleEvent(ev);
    expect(handle({ type: 'queued', requestId: id, position: 1 })).toBe(true);
    expect(t.map.store.get().run?.stageText).toBe('Waiting for the model to load…');
    t.app.set({ model: { loaded: {} as LoadedModelInfo, loading: null } });
    handle({ type: 'queued', requestId: id, position: 1 });
    expect(t.map.store.get().run?.stageText).toBe('Queued behind another job…');
    handle({ type: 'progress', requestId: id, stage: 'visloc', message: 'Encoding the database' });
    expect(t.map.store.get().run).toMatchObject({ status: 'running', stageText: 'Encoding the database' });
    handle({ type: 'visloc-query', requestId: id, result: query(1, 'q1.png'), done: 1, total: 2 });
    expect(t.map.store.get().run).toMatchObject({ status: 'running', stageText: 'Localized q1.png (1 of 2)', done: 1 });
    expect(t.map.store.get().results.map((r) => r?.name ?? null)).toEqual([null, 'q1.png']);

    t.map.actions.cancel();
    t.map.actions.cancel();
    expect(t.cancelled).toEqual([id]);
    handle({ type: 'progress', requestId: id, stage: 'visloc', message: 'Decoding' });
    handle({ type: 'visloc-query', requestId: id, result: query(0, 'q0.png'), done: 2, total: 2 });
    expect(t.map.store.get().run).toMatchObject({ status: 'cancelling', stageText: 'Cancelling…', done: 2 });
    expect(t.map.store.get().results.map((r) => r?.name ?? null)).toEqual(['q0.png', 'q1.png']);

    expect(handle({ type: 'queued', requestId: id + 1, position: 1 })).toBe(false);
    expect(handle({ type: 'cancelled', requestId: id, wasRunning: true })).toBe(true);
    expect(t.map.store.get().run).toBeNull();
    expect(t.map.store.get().outcome).toEqual({ status: 'cancelled', summary: null });
  });
});
