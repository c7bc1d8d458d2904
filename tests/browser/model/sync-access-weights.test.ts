/**
 * The worker's read path for weights in OPFS: ORT reads each tensor through FileSystemSyncAccessHandle of the
 * chunk files into one reused scratch buffer (ranges across chunk boundaries included), golden parity, the
 * handles closed once the sessions exist, and FileReaderSync when a handle is already held elsewhere.
 */
import { expect, it } from 'vitest';
import { parseSafetensorsHeader } from '../../../src/checkpoint/safetensors.ts';
import { parseReloc3rConfig } from '../../../src/model/config.ts';
import { GOLDEN_CASES, PARITY_TOLERANCE, type ReadFile, loadGoldenCase } from '../../support/reloc3r-golden.ts';
import { fetchShared } from '../support/shared.ts';
import type { PathRun, SyncAccessReply, SyncAccessRequest } from './sync-access-weights.worker.ts';

const readGolden: ReadFile = (p) => fetchShared(`golden/reloc3r-small/${p}`);
const KEYS = ['rot9', 't', 'pose', 'encOut', 'decOut'] as const;

it('reads the weights through OPFS access handles into one scratch buffer, closes them, falls back when held', async () => {
  const config = parseReloc3rConfig(JSON.parse(new TextDecoder().decode(await readGolden('config.json'))));
  const bytes = await readGolden('model.safetensors');
  const index = parseSafetensorsHeader(bytes, bytes.byteLength);
  const cases = await Promise.all(GOLDEN_CASES.slice(0, 2).map((c) => loadGoldenCase(c, readGolden)));
  // An odd chunk size, so that many tensors span two chunk files.
  const chunkBytes = 100_003;
  const worker = new Worker(new URL('./sync-access-weights.worker.ts', import.meta.url), { type: 'module' });
  const reply = await new Promise<SyncAccessReply>((resolve, reject) => {
    worker.onmessage = (ev: MessageEvent<SyncAccessReply>) => resolve(ev.data);
    worker.onerror = (ev) => reject(new Error(ev.message || 'the worker failed to load'));
    worker.postMessage({ bytes, config, index, chunkBytes, cases } satisfies SyncAccessRequest);
  });
  worker.terminate();
  if (!reply.ok) throw new Error(reply.message);
  expect(reply.chunks).toBe(Math.ceil(bytes.byteLength / chunkBytes));
  const tensors = [...index.tensors.values()].map((t) => `${t.byteOffset}+${t.byteLength}`);
  const spanning = [...index.tensors.values()].filter(
    (t) => Math.floor(t.byteOffset / chunkBytes) !== Math.floor((t.byteOffset + t.byteLength - 1) / chunkBytes),
  );
  expect(spanning.length).toBeGreaterThan(0);
  const expectRun = (run: PathRun, path: string) => {
    expect(run.path).toBe(path);
    expect(run.wrongReads).toBe(0);
    expect(run.ranges.filter((r) => !tensors.includes(r))).toEqual([]);
    expect(new Set(run.ranges).size).toBe(tensors.length);
    for (const err of run.errors) for (const k of KEYS) expect(err[k], k).toBeLessThanOrEqual(PARITY_TOLERANCE[k]);
  };
  expectRun(reply.handles, 'sync-access-handle');
  expect(reply.handles.fallbackReason).toBeNull();
  expect(reply.reopenedAfterClose).toBe(true);
  expectRun(reply.held, 'file-reader-sync');
  expect(reply.held.fallbackReason).toMatch(/access handle could not be opened/);
  expect(reply.reopenedAfterFallback).toBe(true);
});
