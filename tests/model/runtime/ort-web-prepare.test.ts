/**
 * OrtRuntime.prepare on onnxruntime-web (in Node, its WASM build): ORT started in the background by a throwaway
 * session while the real sessions are already being asked for; they wait for it (ORT unmounts every session's
 * external data when any creation ends) and keep golden parity.
 */
import { describe, expect, it } from 'vitest';
import { createOrtWebRuntime, ortWebFacts } from '../../../src/model/runtime/ort-web.ts';
import { GOLDEN_CASES, PARITY_TOLERANCE, loadGoldenCase, measureParity } from '../../support/reloc3r-golden.ts';
import { buildModel, readGolden, smallModelFiles } from '../../support/small-model.ts';

describe('onnxruntime-web prepare', () => {
  it('starts ORT before the first session, and sessions asked for meanwhile keep their external data', async () => {
    const runtime = createOrtWebRuntime({ numThreads: 1 });
    expect(ortWebFacts().wasmThreads).toBeNull();
    runtime.prepare?.('wasm');
    const { config, bytes } = await smallModelFiles();
    // Two models at once: their sessions interleave with the warm-up's unless creation is serial.
    const [a, b] = await Promise.all([buildModel(runtime, bytes, config), buildModel(runtime, bytes, config)]);
    expect(ortWebFacts().wasmThreads).toBe(1);
    for (const m of [a, b]) {
      const err = await measureParity(m, await loadGoldenCase(GOLDEN_CASES[0], readGolden));
      for (const k of ['rot9', 't', 'pose'] as const) expect(err[k]).toBeLessThanOrEqual(PARITY_TOLERANCE[k]);
      await m.dispose();
    }
  });
});
