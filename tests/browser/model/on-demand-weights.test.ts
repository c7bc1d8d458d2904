/**
 * onnxruntime-web reading the weights one tensor at a time while it creates each session (OnDemandBytes), instead
 * of each session's byte ranges staged in JS buffers: the ORT contract it relies on (each initializer through
 * subarray, nothing else read), golden parity, a failed read's message, and the app's path in a Web Worker.
 */
import { describe, expect, it } from 'vitest';
import type { SyncByteSource } from '../../../src/checkpoint/byte-source.ts';
import { parseSafetensorsHeader } from '../../../src/checkpoint/safetensors.ts';
import { parseReloc3rConfig } from '../../../src/model/config.ts';
import { Reloc3rModel } from '../../../src/model/reloc3r-model.ts';
import { OnDemandBytes } from '../../../src/model/runtime/external-data-on-demand.ts';
import { createOrtWebRuntime } from '../../../src/model/runtime/ort-web.ts';
import type { OrtRuntime } from '../../../src/model/runtime/types.ts';
import {
  GOLDEN_CASES,
  PARITY_TOLERANCE,
  type ReadFile,
  loadGoldenCase,
  measureParity,
} from '../../support/reloc3r-golden.ts';
import { fetchShared } from '../support/shared.ts';
import type { OnDemandReply, OnDemandRequest } from './on-demand-weights.worker.ts';

const readGolden: ReadFile = (p) => fetchShared(`golden/reloc3r-small/${p}`);
const runtime = createOrtWebRuntime({ numThreads: 1 });
const KEYS = ['rot9', 't', 'pose', 'encOut', 'decOut'] as const;

async function golden() {
  const config = parseReloc3rConfig(JSON.parse(new TextDecoder().decode(await readGolden('config.json'))));
  const bytes = await readGolden('model.safetensors');
  return { config, bytes, index: parseSafetensorsHeader(bytes, bytes.byteLength) };
}

/** A synchronous source over `bytes` that records every read and hands out fresh buffers. */
function recordingSource(bytes: Uint8Array, failAfter = Infinity) {
  const reads: Uint8Array[] = [];
  const ranges: string[] = [];
  const source: SyncByteSource = {
    size: bytes.byteLength,
    read: async () => {
      throw new Error('the asynchronous read must not be used when the runtime reads on demand');
    },
    readSync: (offset, length) => {
      if (reads.length >= failAfter) throw new Error('the disk went away');
      const out = bytes.slice(offset, offset + length);
      reads.push(out);
      ranges.push(`${offset}+${length}`);
      return out;
    },
  };
  return { source, reads, ranges };
}

describe('weights read by onnxruntime-web one tensor at a time (OnDemandBytes)', () => {
  it('reads every tensor through subarray, frees each buffer once copied, and keeps golden parity', async () => {
    const { config, bytes, index } = await golden();
    const { source, reads, ranges } = recordingSource(bytes);
    const handed: unknown[] = [];
    const recording: OrtRuntime = {
      ...runtime,
      createSession(graph, externalData, cfg) {
        handed.push(...externalData.map((e) => e.data));
        return runtime.createSession(graph, externalData, cfg);
      },
    };
    const m = await Reloc3rModel.create({
      runtime: recording,
      config,
      index,
      weights: source,
      encoderParts: 2,
      debugOutputs: true,
    });
    expect(handed.length).toBe(m.info.encoder.externalParts + m.info.decoder.externalParts);
    expect(handed.every((d) => d instanceof OnDemandBytes)).toBe(true);
    // One read per initializer, each exactly one checkpoint tensor's bytes, every tensor read.
    const tensors = [...index.tensors.values()].map((t) => `${t.byteOffset}+${t.byteLength}`);
    expect(ranges.filter((r) => !tensors.includes(r))).toEqual([]);
    expect(new Set(ranges).size).toBe(tensors.length);
    expect(reads.every((r) => r.byteLength === 0)).toBe(true); // detached: ORT copied each one
    for (const spec of GOLDEN_CASES) {
      const err = await measureParity(m, await loadGoldenCase(spec, readGolden));
      for (const k of KEYS) expect(err[k], `${spec.name} ${k}`).toBeLessThanOrEqual(PARITY_TOLERANCE[k]);
    }
    await m.dispose();
  });

  it('a read that fails while ORT creates the session is the error, not ORT\'s "failed to load"', async () => {
    const { config, bytes, index } = await golden();
    const { source } = recordingSource(bytes, 5);
    await expect(Reloc3rModel.create({ runtime, config, index, weights: source })).rejects.toThrow(
      'reading the weights failed: the disk went away',
    );
  });

  it.each(['cpu', 'default'] as const)(
    "the app's path in a Web Worker: a Blob read with FileReaderSync, on demand, keeps golden parity (%s build)",
    async (build) => {
      const { config, bytes, index } = await golden();
      const cases = await Promise.all(GOLDEN_CASES.slice(0, 2).map((c) => loadGoldenCase(c, readGolden)));
      const worker = new Worker(new URL('./on-demand-weights.worker.ts', import.meta.url), { type: 'module' });
      const reply = await new Promise<OnDemandReply>((resolve, reject) => {
        worker.onmessage = (ev: MessageEvent<OnDemandReply>) => resolve(ev.data);
        worker.onerror = (ev) => reject(new Error(ev.message || 'the worker failed to load'));
        const req: OnDemandRequest = {
          weights: new Blob([bytes as BlobPart]),
          config,
          index,
          encoderParts: 2,
          cases,
          build,
        };
        worker.postMessage(req);
      });
      worker.terminate();
      if (!reply.ok) throw new Error(reply.message);
      expect(reply.otherParts).toBe(0);
      expect(reply.onDemandParts).toBe(reply.expectedParts);
      for (const err of reply.errors) for (const k of KEYS) expect(err[k], k).toBeLessThanOrEqual(PARITY_TOLERANCE[k]);
    },
  );
});
