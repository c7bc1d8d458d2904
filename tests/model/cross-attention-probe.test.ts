/**
 * The decoder cross-attention probe (graph/cross-attention-probe.ts through Reloc3rModel.crossAttention) against
 * the reference's probabilities in golden/reloc3r-small, on onnxruntime-node and onnxruntime-web WASM in Node.
 */
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import type { Reloc3rConfig } from '../../src/model/config.ts';
import { buildDecoderGraph } from '../../src/model/graph/decoder.ts';
import { defaultProbeBlock } from '../../src/model/graph/cross-attention-probe.ts';
import { onnx } from 'onnx-proto';
import type { Reloc3rModel } from '../../src/model/reloc3r-model.ts';
import { ortNodeRuntime } from '../../src/model/runtime/ort-node.ts';
import { createOrtWebRuntime } from '../../src/model/runtime/ort-web.ts';
import { validateCheckpoint } from '../../src/model/checkpoint.ts';
import { parseSafetensorsHeader } from '../../src/checkpoint/safetensors.ts';
import { planWeightLayout } from '../../src/model/graph/initializers.ts';
import {
  CROSS_ATTENTION_CASES,
  loadGoldenCrossAttention,
  measureCrossAttention,
  type GoldenCrossAttention,
} from '../support/cross-attention-golden.ts';
import { GOLDEN_CASES, loadGoldenCase, type GoldenCase } from '../support/reloc3r-golden.ts';
import { buildModel, readGolden, smallModelFiles } from '../support/small-model.ts';

const TOLERANCE = 1e-6;
let config: Reloc3rConfig;
let bytes: Uint8Array;
const models: Record<string, Reloc3rModel> = {};
const cases = new Map<string, { c: GoldenCase; attn: GoldenCrossAttention }>();

beforeAll(async () => {
  ({ config, bytes } = await smallModelFiles());
  models['onnxruntime-node'] = await buildModel(ortNodeRuntime, bytes, config, { debugOutputs: false });
  models['onnxruntime-web wasm'] = await buildModel(createOrtWebRuntime({ numThreads: 1 }), bytes, config, {
    debugOutputs: false,
  });
  models['onnxruntime-node, mha decoder'] = await buildModel(ortNodeRuntime, bytes, config, {
    debugOutputs: false,
    attention: 'mha',
  });
  // The app's WASM path: the encoder as two sessions, whose tokens the probe takes.
  models['onnxruntime-web wasm, encoder in 2 sessions'] = await buildModel(
    createOrtWebRuntime({ numThreads: 1 }),
    bytes,
    config,
    { debugOutputs: false, encoderParts: 2 },
  );
  for (const name of CROSS_ATTENTION_CASES) {
    const spec = GOLDEN_CASES.find((s) => s.name === name)!;
    cases.set(name, {
      c: await loadGoldenCase(spec, readGolden),
      attn: await loadGoldenCrossAttention(name, readGolden),
    });
  }
});
afterAll(() => Promise.all(Object.values(models).map((m) => m.dispose())));

describe('cross-attention probe vs the reference probabilities', () => {
  for (const runtime of [
    'onnxruntime-node',
    'onnxruntime-web wasm',
    'onnxruntime-web wasm, encoder in 2 sessions',
    'onnxruntime-node, mha decoder',
  ]) {
    it.each(CROSS_ATTENTION_CASES)(`${runtime}: %s, every block and head within 1e-6, rows sum to 1`, async (name) => {
      const { c, attn } = cases.get(name)!;
      const err = await measureCrossAttention(models[runtime], c, attn);
      console.info(`[cross-attention ${runtime}] ${name}: ${JSON.stringify(err)}`);
      expect(err.q1).toBeLessThanOrEqual(TOLERANCE);
      expect(err.q2).toBeLessThanOrEqual(TOLERANCE);
      expect(err.rowSum).toBeLessThanOrEqual(1e-5);
    });
  }

  it('one block on its own equals that block of the all-blocks golden array', async () => {
    const { c, attn } = cases.get('case-224-vs-512x384')!;
    const model = models['onnxruntime-node'];
    const [i1, i2] = c.images;
    const e1 = await model.encode(i1.data, i1.height, i1.width);
    const e2 = await model.encode(i2.data, i2.height, i2.width);
    const maps = await model.crossAttention(e1, e2, [1]);
    expect(maps.blocks).toEqual([1]);
    expect(maps.grid1).toEqual({ rows: 14, cols: 14 });
    expect(maps.grid2).toEqual({ rows: 24, cols: 32 });
    const per = attn.q1.data.length / attn.q1.shape[0];
    let worst = 0;
    for (let i = 0; i < per; i++) worst = Math.max(worst, Math.abs(maps.q1[i] - attn.q1.data[per + i]));
    expect(maps.q1.length).toBe(per);
    expect(worst).toBeLessThanOrEqual(TOLERANCE);
    // The normal decode still gives the same pose after the probe ran (its session is separate).
    const before = await model.decode(e1, e2);
    await model.crossAttention(e1, e2, [0]);
    const after = await model.decode(e1, e2);
    expect(Array.from(after.view2.rot9)).toEqual(Array.from(before.view2.rot9));
  });

  it('refuses blocks that do not exist, naming the valid range', async () => {
    const { c } = cases.get('case-224')!;
    const model = models['onnxruntime-node'];
    const e = await model.encode(c.images[0].data, c.images[0].height, c.images[0].width);
    expect(() => model.crossAttention(e, e, [2])).toThrow(/block 2 does not exist \(the decoder has blocks 0\.\.1\)/);
    expect(() => model.crossAttention(e, e, [])).toThrow(/no decoder block/);
  });

  it('default block: dec_blocks[5] of 12 (the paper figures), the middle block otherwise', () => {
    expect(defaultProbeBlock({ ...config, decDepth: 12 })).toBe(5);
    expect(defaultProbeBlock({ ...config, decDepth: 2 })).toBe(0);
    expect(defaultProbeBlock({ ...config, decDepth: 7 })).toBe(3);
  });

  it('the normal decoder graph has only the pose outputs (the probe is a graph of its own)', () => {
    const checkpoint = validateCheckpoint(parseSafetensorsHeader(bytes, bytes.byteLength), config);
    const graph = buildDecoderGraph(config, checkpoint, {
      computeType: 'float32',
      layout: (keys) => planWeightLayout(checkpoint, keys, 'ranges', 'model.safetensors'),
    });
    const outputs = onnx.ModelProto.decode(graph.model).graph!.output!.map((o) => o.name);
    expect(outputs).toEqual(['rot9_1', 't_1', 'rot9_2', 't_2']);
  });
});
