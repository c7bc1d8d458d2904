/// <reference lib="webworker" />
// The worker's OPFS read path: the golden checkpoint as chunk files in OPFS, read by ORT through access handles.
import { Reloc3rModel } from '../../../src/model/reloc3r-model.ts';
import { createOrtWebCpuRuntime } from '../../../src/model/runtime/ort-web-cpu.ts';
import type { Reloc3rConfig } from '../../../src/model/config.ts';
import type { WeightIndex } from '../../../src/checkpoint/weight-index.ts';
import type { SyncAccessHandleLike, ViewByteSource } from '../../../src/checkpoint/sync-access-source.ts';
import { openWeightsSource } from '../../../src/worker/model-source.ts';
import { type GoldenCase, type ParityErrors, measureParity } from '../../support/reloc3r-golden.ts';
import { errorMessage } from '../../../src/common/error-message.ts';

export interface SyncAccessRequest {
  bytes: Uint8Array;
  config: Reloc3rConfig;
  index: WeightIndex;
  chunkBytes: number;
  cases: GoldenCase[];
}

export interface PathRun {
  path: string;
  fallbackReason: string | null;
  /** Reads ORT asked for: `offset+length`, and how many handed bytes differed from the file's. */
  ranges: string[];
  wrongReads: number;
  errors: ParityErrors[];
}

export type SyncAccessReply =
  | {
      ok: true;
      chunks: number;
      handles: PathRun;
      reopenedAfterClose: boolean;
      held: PathRun;
      reopenedAfterFallback: boolean;
    }
  | { ok: false; message: string };

type FileHandle = FileSystemFileHandle & { createSyncAccessHandle(): Promise<SyncAccessHandleLike> };

async function writeChunks(bytes: Uint8Array, chunkBytes: number): Promise<FileHandle[]> {
  const root = await navigator.storage.getDirectory();
  await root.removeEntry('sync-access-test', { recursive: true }).catch(() => undefined);
  const dir = await root.getDirectoryHandle('sync-access-test', { create: true });
  const handles: FileHandle[] = [];
  for (let at = 0, i = 0; at < bytes.byteLength; at += chunkBytes, i++) {
    const h = (await dir.getFileHandle(`c${i}`, { create: true })) as FileHandle;
    const w = await h.createWritable();
    await w.write(bytes.slice(at, at + chunkBytes));
    await w.close();
    handles.push(h);
  }
  return handles;
}

async function reopens(handles: FileHandle[]): Promise<boolean> {
  try {
    const opened = await Promise.all(handles.map((h) => h.createSyncAccessHandle()));
    opened.forEach((h) => h.close());
    return true;
  } catch {
    return false;
  }
}

async function runOnce(req: SyncAccessRequest, blob: Blob, handles: FileHandle[]): Promise<PathRun> {
  const opened = await openWeightsSource(blob, handles, req.index);
  const ranges: string[] = [];
  let wrongReads = 0;
  const check = (offset: number, got: Uint8Array) => {
    const want = req.bytes.subarray(offset, offset + got.byteLength);
    if (got.byteLength !== want.byteLength || got.some((b, i) => b !== want[i])) wrongReads++;
    ranges.push(`${offset}+${got.byteLength}`);
  };
  const s = opened.source as ViewByteSource;
  const recorded: ViewByteSource = {
    size: s.size,
    read: (o, l) => s.read(o, l),
    readSync: (o, l) => {
      const b = s.readSync(o, l);
      check(o, b);
      return b;
    },
    ...(typeof s.readSyncView === 'function'
      ? {
          readSyncView: (o: number, l: number) => {
            const b = s.readSyncView(o, l);
            check(o, b);
            return b;
          },
        }
      : {}),
  } as ViewByteSource;
  let model: Reloc3rModel;
  try {
    model = await Reloc3rModel.create({
      runtime: createOrtWebCpuRuntime({ numThreads: 1 }),
      config: req.config,
      index: req.index,
      weights: recorded,
      encoderParts: 2,
      debugOutputs: true,
    });
  } finally {
    opened.close();
  }
  const errors: ParityErrors[] = [];
  for (const c of req.cases) errors.push(await measureParity(model, c));
  await model.dispose();
  return { path: opened.path, fallbackReason: opened.fallbackReason, ranges, wrongReads, errors };
}

self.onmessage = async (ev: MessageEvent<SyncAccessRequest>) => {
  const req = ev.data;
  try {
    const handles = await writeChunks(req.bytes, req.chunkBytes);
    const blob = new Blob(await Promise.all(handles.map((h) => h.getFile())));
    const viaHandles = await runOnce(req, blob, handles);
    const reopenedAfterClose = await reopens(handles);
    // Another holder of the last chunk: the source must fall back and close the handles it opened before.
    const holder = await handles[handles.length - 1].createSyncAccessHandle();
    let held: PathRun;
    try {
      held = await runOnce(req, blob, handles);
    } finally {
      holder.close();
    }
    const reopenedAfterFallback = await reopens(handles);
    postMessage({
      ok: true,
      chunks: handles.length,
      handles: viaHandles,
      reopenedAfterClose,
      held,
      reopenedAfterFallback,
    } satisfies SyncAccessReply);
  } catch (e) {
    postMessage({ ok: false, message: errorMessage(e) } satisfies SyncAccessReply);
  }
};
