/**
 * web/pair/controller.ts with a fake worker client: picked files are checked in the worker (thumbnails of the
 * asked size; a bad file gives its message and the slot keeps its image; a stale answer is dropped); Run sends
 * `run` with both files and the resolution setting; queued / progress / result / cancelled / error events become
 * state and messages; the result and the crops land together and the scene input derives from them; a view
 * setting changes a setting only (nothing is sent, the result object stays); late events and other requests'.
 */
import { describe, expect, it } from 'vitest';
import { createPairMode, PREVIEW_SIZE } from '../../../web/pair/controller.ts';
import { pairSceneInput } from '../../../web/pair/scene-input.ts';
import { parseSettings, type Settings } from '../../../web/shell/settings.ts';
import { createStore, initialState, withMessage, withoutTopic, type AppState } from '../../../web/shell/state.ts';
import type { ClientRequest } from '../../../src/worker/client.ts';
import type { LoadedModelInfo, PairResultData, WorkerEvent } from '../../../src/worker/protocol.ts';

const loaded = { label: 'model.safetensors', backend: 'wasm', dtype: 'fp32' } as LoadedModelInfo;

class Bitmap {
  closed = false;
  constructor(
    readonly width = 40,
    readonly height = 30,
  ) {}
  close(): void {
    this.closed = true;
  }
}
const bitmap = (w?: number, h?: number): ImageBitmap => new Bitmap(w, h) as unknown as ImageBitmap;
const isClosed = (b: ImageBitmap | undefined): boolean => (b as unknown as Bitmap).closed;

interface Pending {
  file: File;
  previewSize: number;
  resolve: () => void;
  reject: (e: Error) => void;
}

function setup() {
  const app = createStore<AppState>(initialState(parseSettings(null)));
  app.set({ model: { loaded, loading: null } });
  const sent: Array<ClientRequest & { requestId: number }> = [];
  const cancelled: number[] = [];
  const pending: Pending[] = [];
  /** Every thumbnail the fake worker made, in order. */
  const previews: ImageBitmap[] = [];
  const settingsPatches: Array<Partial<Settings>> = [];
  let nextId = 10;
  let example: () => Promise<File[]> = () => Promise.reject(new Error('examples/a.jpg: HTTP 404'));
  const client = {
    send(req: ClientRequest): number {
      const requestId = nextId++;
      sent.push({ ...req, requestId });
      return requestId;
    },
    cancel(id: number) {
      cancelled.push(id);
    },
    crossAttention: () => Promise.reject(new Error('not used by these tests')),
    inspect(file: File, previewSize: number) {
      return new Promise<Extract<WorkerEvent, { type: 'image-info' }>>((resolve, reject) => {
        pending.push({
          file,
          previewSize,
          resolve: () => {
            const preview = bitmap();
            previews.push(preview);
            resolve({
              type: 'image-info',
              requestId: 0,
              name: file.name,
              width: 640,
              height: 480,
              format: 'png',
              preview,
            });
          },
          reject,
        });
      });
    },
  };
  const pair = createPairMode({
    app,
    client,
    message: (kind, topic, text) => app.set((s) => ({ messages: withMessage(s.messages, kind, topic, text) })),
    clearTopic: (topic) => app.set((s) => ({ messages: withoutTopic(s.messages, topic) })),
    updateSettings: (patch) => {
      settingsPatches.push(patch);
      app.set((s) => ({ settings: { ...s.settings, ...patch } }));
    },
    examplePair: () => example(),
  });
  const settle = () => new Promise((r) => setTimeout(r, 0));
  return {
    app,
    pair,
    sent,
    cancelled,
    pending,
    previews,
    settingsPatches,
    settle,
    setExample: (f: () => Promise<File[]>) => (example = f),
    messages: () => app.get().messages.map((m) => [m.kind, m.topic, m.text]),
    /** Answers every pending inspection: a file named *.bad.png fails like the worker's decoder would. */
    async answerAll() {
      for (const p of pending.splice(0)) {
        if (p.file.name.endsWith('.bad.png')) p.reject(new Error(`${p.file.name}: the image data is corrupt`));
        else p.resolve();
      }
      await settle();
    },
  };
}

const png = (name: string): File => new File([new Uint8Array(8)], name, { type: 'image/png' });

const T_1from2 = [
  [0, 0, 1, 2],
  [0, 1, 0, 0],
  [-1, 0, 0, 0],
  [0, 0, 0, 1],
];
const T_2from1 = [
  [0, 0, -1, 0],
  [0, 1, 0, 0],
  [1, 0, 0, -2],
  [0, 0, 0, 1],
];

function result(total: number): PairResultData & { timingsMs: { total: number } } {
  return {
    T_1from2,
    T_2from1,
    inputShape1: [224, 288],
    inputShape2: [288, 224],
    resolution: 224,
    backend: 'wasm',
    dtype: 'fp32',
    model: 'model.safetensors',
    images: [
      { name: 'a.png', width: 640, height: 480 },
      { name: 'b.png', width: 480, height: 640 },
    ],
    timingsMs: { decodeImages: 1, preprocess: 1, encode1: 1, encode2: 1, decode: 1, total },
  } as PairResultData & { timingsMs: { total: number } };
}

async function withPair(t: ReturnType<typeof setup>): Promise<void> {
  t.pair.actions.setImages(0, [png('a.png'), png('b.png')]);
  await t.answerAll();
}

describe('pair mode controller', () => {
  it('two files fill both slots from the worker’s check; a bad one keeps the slot’s image, with its message', async () => {
    const t = setup();
    t.pair.actions.setImages(0, [png('a.png'), png('b.png')]);
    expect(t.pending.map((p) => [p.file.name, p.previewSize])).toEqual([
      ['a.png', 480],
      ['b.png', 480],
    ]);
    expect(PREVIEW_SIZE).toBe(480);
    expect(t.pair.store.get().imageBusy).toEqual([true, true]);
    await t.answerAll();
    const [a, b] = t.pair.store.get().images;
    expect([a?.name, a?.width, a?.height, a?.format, b?.name]).toEqual(['a.png', 640, 480, 'png', 'b.png']);
    expect(t.pair.store.get().imageBusy).toEqual([false, false]);

    t.pair.actions.setImages(1, [png('c.bad.png')]);
    await t.answerAll();
    expect(t.pair.store.get().images[1]).toBe(b);
    expect(t.messages()).toEqual([['error', 'image-1', 'Image 2: c.bad.png: the image data is corrupt']]);

    t.pair.actions.setImages(1, [png('d.png')]);
    await t.answerAll();
    expect(t.pair.store.get().images[1]?.name).toBe('d.png');
    expect(isClosed(b?.preview)).toBe(true);
    expect(t.messages()).toEqual([]); // the slot's error is cleared by its new image
  });

  it('more than two files: a warning, and the first two are used (from the slot dropped on)', async () => {
    const t = setup();
    t.pair.actions.setImages(1, [png('x.png'), png('y.png'), png('z.png')]);
    await t.answerAll();
    expect(t.pair.store.get().images.map((s) => s?.name)).toEqual(['y.png', 'x.png']);
    expect(t.messages()).toEqual([['warning', 'images', '3 files were dropped; the first two are used.']]);
  });

  it('swap exchanges the slots; an inspection answered after the swap is dropped and its thumbnail closed', async () => {
    const t = setup();
    await withPair(t);
    const [a, b] = t.pair.store.get().images;
    t.pair.actions.setImages(0, [png('late.png')]);
    t.pair.actions.swapImages();
    expect(t.pair.store.get().images).toEqual([b, a]);
    await t.answerAll();
    expect(isClosed(t.previews.at(-1))).toBe(true);
    expect(t.pair.store.get().images).toEqual([b, a]);
    expect(t.pair.store.get().imageBusy).toEqual([false, false]);
  });

  it('Run sends both files at the resolution setting; queued, progress and result become state', async () => {
    const t = setup();
    await withPair(t);
    t.app.set((s) => ({ settings: { ...s.settings, resolution: 512 } }));
    t.pair.actions.run();
    expect(t.sent).toHaveLength(1);
    const req = t.sent[0];
    expect(req).toMatchObject({ type: 'run', resolution: 512 });
    const images = (req as unknown as { images: Array<{ kind: string; file: File }> }).images;
    expect(images.map((p) => [p.kind, p.file.name])).toEqual([
      ['file', 'a.png'],
      ['file', 'b.png'],
    ]);
    const id = req.requestId;
    expect(t.pair.store.get().run).toEqual({ active: [id], current: id, stageText: 'Starting…' });

    // Queued in the worker: behind another job, or behind a model load (the video and map modes' texts).
    expect(t.pair.handleEvent({ type: 'queued', requestId: id, position: 1 })).toBe(true);
    expect(t.pair.store.get().run.stageText).toBe('Queued behind another job…');
    t.app.set({ model: { loaded, loading: { requestId: 1 } as AppState['model']['loading'] } });
    expect(t.pair.handleEvent({ type: 'queued', requestId: id, position: 1 })).toBe(true);
    expect(t.pair.store.get().run.stageText).toBe('Waiting for the model to load…');
    t.pair.handleEvent({ type: 'progress', requestId: id, stage: 'encode-1', message: 'Encoding image 1…' });
    expect(t.pair.store.get().run.stageText).toBe('Encoding image 1…');

    const crops: [ImageBitmap, ImageBitmap] = [bitmap(288, 224), bitmap(224, 288)];
    const r = result(2615.3);
    expect(t.pair.handleEvent({ type: 'result', requestId: id, result: r, previews: crops })).toBe(true);
    const s = t.pair.store.get();
    expect(s.result).toBe(r);
    expect(s.resultCrops).toBe(crops);
    expect(s.run).toEqual({ active: [], current: null, stageText: 'Done in 2.62 s' });

    // The scene input: raw T_1from2, the crops as textures, aspect = W / H of each network input.
    expect(pairSceneInput(s)).toEqual({
      T_1from2,
      image1: crops[0],
      image2: crops[1],
      aspect1: 288 / 224,
      aspect2: 224 / 288,
    });

    // A second result replaces the crops; the first ones are closed.
    t.pair.actions.run();
    const id2 = t.sent[1].requestId;
    t.pair.handleEvent({ type: 'result', requestId: id2, result: result(12.4), previews: [bitmap(), bitmap()] });
    expect(crops.every(isClosed)).toBe(true);
    expect(t.pair.store.get().run.stageText).toBe('Done in 12 ms');
  });

  it('Run with no model loaded or loading sends nothing and says to load one (as the video and map modes)', async () => {
    const t = setup();
    await withPair(t);
    t.app.set({ model: { loaded: null, loading: null } });
    t.pair.actions.run();
    t.pair.actions.compareWithFp32();
    expect(t.sent).toEqual([]);
    expect(t.messages()).toEqual([['error', 'run', 'Load a model first (Model, above).']]);
    expect(t.pair.store.get().run).toEqual({ active: [], current: null, stageText: null });
    // A model being loaded is enough: the run waits for it in the worker's queue.
    t.app.set({ model: { loaded: null, loading: { requestId: 1 } as AppState['model']['loading'] } });
    t.pair.actions.run();
    expect(t.sent).toHaveLength(1);
    expect(t.messages()).toEqual([]);
    expect(t.pair.store.get().run.stageText).toBe('Waiting for the model to load…');
  });

  it('a view setting changes the setting only: nothing is sent and the result object stays', async () => {
    const t = setup();
    await withPair(t);
    t.pair.actions.run();
    const r = result(100);
    t.pair.handleEvent({ type: 'result', requestId: t.sent[0].requestId, result: r, previews: [bitmap(), bitmap()] });
    const before = t.pair.store.get();
    t.pair.actions.setFrustumScale(0.7);
    t.pair.actions.setFrustumScale(0);
    t.pair.actions.setFrustumScale(Number.NaN);
    expect(t.settingsPatches).toEqual([{ frustumScale: 0.7 }]);
    expect(t.app.get().settings.frustumScale).toBe(0.7);
    expect(t.sent).toHaveLength(1);
    expect(t.pair.store.get()).toBe(before);
    t.pair.actions.setResolution(512);
    expect(t.settingsPatches.at(-1)).toEqual({ resolution: 512 });
    expect(t.sent).toHaveLength(1);
  });

  it('cancel: every active run is cancelled; the status says so when the last one ends', async () => {
    const t = setup();
    await withPair(t);
    t.pair.actions.run();
    t.pair.actions.run();
    const [id1, id2] = t.sent.map((r) => r.requestId);
    t.pair.actions.cancelRun();
    expect(t.cancelled).toEqual([id1, id2]);
    expect(t.pair.store.get().run.stageText).toBe('Cancelling…');
    t.pair.handleEvent({ type: 'cancelled', requestId: id2, wasRunning: false });
    expect(t.pair.store.get().run).toEqual({ active: [id1], current: id1, stageText: 'Cancelling…' });
    t.pair.handleEvent({ type: 'cancelled', requestId: id1, wasRunning: true });
    expect(t.pair.store.get().run).toEqual({ active: [], current: null, stageText: 'Run cancelled' });
    expect(t.pair.store.get().result).toBeNull();
  });

  it('errors: an image’s names the image; no-model forgets the model; a new run clears the run messages', async () => {
    const t = setup();
    await withPair(t);
    t.pair.actions.run();
    const id = t.sent[0].requestId;
    t.pair.handleEvent({ type: 'error', requestId: id, code: 'too-small', message: 'b.png is 10×10', imageIndex: 1 });
    expect(t.messages()).toEqual([['error', 'image-1', 'Image 2: b.png is 10×10']]);
    // The failure also shows in the status line under Run (where the user is looking).
    expect(t.pair.store.get().run).toEqual({
      active: [],
      current: null,
      stageText: 'Image 2: b.png is 10×10',
      failed: true,
    });
    expect(t.app.get().model.loaded).toBe(loaded);

    t.pair.actions.run();
    expect(t.messages()).toEqual([]);
    t.pair.handleEvent({
      type: 'error',
      requestId: t.sent[1].requestId,
      code: 'no-model',
      message: 'no model is loaded',
    });
    expect(t.messages()).toEqual([['error', 'run', 'Run failed: no model is loaded']]);
    expect(t.app.get().model.loaded).toBeNull();
  });

  it('other requests’ events are the shell’s; a late event of a finished run is swallowed', async () => {
    const t = setup();
    await withPair(t);
    t.pair.actions.run();
    const id = t.sent[0].requestId;
    expect(t.pair.handleEvent({ type: 'progress', requestId: id + 1, stage: 'download', message: '…' })).toBe(false);
    expect(t.pair.handleEvent({ type: 'ready', capabilities: {} as never })).toBe(false);
    t.pair.handleEvent({ type: 'cancelled', requestId: id, wasRunning: true });
    const late: [ImageBitmap, ImageBitmap] = [bitmap(), bitmap()];
    expect(t.pair.handleEvent({ type: 'result', requestId: id, result: result(1), previews: late })).toBe(true);
    expect(t.pair.store.get().result).toBeNull();
    expect(late.every(isClosed)).toBe(true);
  });

  it('a worker crash drops the queued and running runs', async () => {
    const t = setup();
    await withPair(t);
    t.pair.actions.run();
    t.pair.actions.run();
    t.pair.onWorkerCrash();
    expect(t.pair.store.get().run).toEqual({ active: [], current: null, stageText: null });
  });

  it('the example pair fills both slots; a failed fetch gives its message', async () => {
    const t = setup();
    t.pair.actions.useExamplePair();
    await t.settle();
    expect(t.messages()).toEqual([
      ['error', 'images', 'The example pair could not be loaded: examples/a.jpg: HTTP 404'],
    ]);
    t.setExample(async () => [png('ex1.jpg'), png('ex2.jpg')]);
    t.pair.actions.useExamplePair();
    await t.settle();
    await t.answerAll();
    expect(t.pair.store.get().images.map((s) => s?.name)).toEqual(['ex1.jpg', 'ex2.jpg']);
  });
});
