/**
 * Structure of the encoder and decoder graphs (src/model/graph/): weights are external initializers named by
 * their official keys, pointing straight into the checkpoint, and are consumed as stored (no load-time copies).
 */
import onnxProto from 'onnx-proto';
import { beforeAll, describe, expect, it } from 'vitest';
import {
  type Checkpoint,
  type CheckpointTensor,
  expectedTensorShapes,
  readCheckpoint,
} from '../../../src/model/checkpoint.ts';
import { DEFAULT_RELOC3R_CONFIG, type Reloc3rConfig } from '../../../src/model/config.ts';
import { buildDecoderGraph } from '../../../src/model/graph/decoder.ts';
import { type BuiltGraph, buildEncoderGraph, encoderBlockRanges } from '../../../src/model/graph/encoder.ts';
import { planWeightLayout } from '../../../src/model/graph/initializers.ts';
import type { WeightDtype } from '../../../src/checkpoint/dtypes.ts';
import { isQuantizedLinearKey, q8ScaleKey } from '../../../src/checkpoint/convert-q8.ts';
import { type RawSafetensorsHeader, rawSafetensorsHeader } from '../../support/safetensors-writer.ts';
import { smallModelFiles } from '../../support/small-model.ts';

const { onnx } = onnxProto;

/** The decoded ModelProto as plain data (protobufjs toObject with defaults and numeric longs). */
interface Model {
  opsetImport: { domain: string; version: number }[];
  graph: {
    node: { opType: string; input: string[]; output: string[]; attribute: { name: string; i: number }[] }[];
    initializer: {
      name: string;
      dims: number[];
      dataType: number;
      dataLocation: number;
      externalData: { key: string; value: string }[];
      int32Data?: number[];
      rawData?: Uint8Array;
    }[];
    input: ValueInfo[];
    output: ValueInfo[];
  };
}
interface ValueInfo {
  name: string;
  type: { tensorType: { shape: { dim: { dimValue: number; dimParam: string }[] } } };
}
const decode = (bytes: Uint8Array): Model =>
  onnx.ModelProto.toObject(onnx.ModelProto.decode(bytes), { longs: Number, defaults: true }) as Model;

/** Ops the portable (plain-attention) graphs may use: all exist on CPU, WASM, JSEP and native WebGPU. */
const PORTABLE_OPS = new Set([
  'Add',
  'Cast',
  'Conv',
  'Gather',
  'Gelu',
  'Gemm',
  'Identity',
  'LayerNormalization',
  'MatMul',
  'Mul',
  'ReduceMean',
  'Relu',
  'Reshape',
  'Softmax',
  'Split',
  'Transpose',
]);

/**
 * Where a weight may be consumed as stored, by input slot. Reshape: the pose head's 1x1-conv weights viewed as
 * [out, in] for Gemm (checked on its own below).
 */
const WEIGHT_SLOTS: Record<string, number[]> = {
  Gemm: [1, 2],
  Conv: [1, 2],
  LayerNormalization: [1, 2],
  Reshape: [0],
};

function consumers(model: Model, name: string) {
  return model.graph.node.flatMap((n) => n.input.map((inp, slot) => ({ n, slot, inp })).filter((x) => x.inp === name));
}

/** A synthetic checkpoint of the given config (header only, as if read from a file), tensors in reverse key order. */
function syntheticCheckpoint(config: Reloc3rConfig, dtype: WeightDtype): Checkpoint {
  const size = dtype === 'F32' ? 4 : 2;
  const tensors = new Map<string, CheckpointTensor>();
  let at = 4096;
  for (const [key, shape] of [...expectedTensorShapes(config)].reverse()) {
    const n = shape.reduce((a, b) => a * b, 1) * size;
    tensors.set(key, { key, dtype, shape, byteOffset: at, byteLength: n });
    at += n;
  }
  return { tensors, dtypes: [dtype] };
}

function build(
  config: Reloc3rConfig,
  checkpoint: Checkpoint,
  which: 'encoder' | 'decoder',
  attention: 'plain' | 'mha' = 'plain',
  computeType: 'float32' | 'float16' = 'float32',
  int8Weights?: 'signed' | 'unsigned',
): { built: BuiltGraph; model: Model } {
  const opts = {
    computeType,
    attention,
    int8Weights,
    layout: (keys: readonly string[]) => planWeightLayout(checkpoint, keys, 'whole-file', 'model.safetensors'),
  };
  const built =
    which === 'encoder' ? buildEncoderGraph(config, checkpoint, opts) : buildDecoderGraph(config, checkpoint, opts);
  return { built, model: decode(built.model) };
}

describe('graphs of the golden small model', () => {
  let config: Reloc3rConfig;
  let header: RawSafetensorsHeader;
  let checkpoint: Checkpoint;
  beforeAll(async () => {
    const files = await smallModelFiles();
    config = files.config;
    header = rawSafetensorsHeader(files.bytes);
    ({ checkpoint } = readCheckpoint(files.bytes, config));
  });

  it.each(['encoder', 'decoder'] as const)(
    '%s: every weight is external at dataStart + data_offsets[0], used as stored',
    (which) => {
      const { built, model } = build(config, checkpoint, which);
      const inits = model.graph.initializer.filter((t) => t.dataLocation === onnx.TensorProto.DataLocation.EXTERNAL);
      expect(inits.map((t) => t.name).sort()).toEqual([...built.keys].sort());
      for (const t of inits) {
        const h = header.tensors.get(t.name)!;
        const ext = Object.fromEntries(t.externalData.map((e) => [e.key, e.value]));
        expect(ext).toEqual({
          location: 'model.safetensors',
          offset: String(header.dataStart + h.data_offsets[0]),
          length: String(h.data_offsets[1] - h.data_offsets[0]),
        });
        expect(t.dims).toEqual(h.shape);
        expect(t.dataType).toBe(onnx.TensorProto.DataType.FLOAT);
        for (const { n, slot } of consumers(model, t.name)) {
          expect(WEIGHT_SLOTS[n.opType] ?? [], `${t.name} feeds ${n.opType}[${slot}]`).toContain(slot);
        }
      }
      // Embedded constants are only shapes, indices and the attention scale: the graph holds no weights.
      const embedded = model.graph.initializer.filter((t) => t.dataLocation !== onnx.TensorProto.DataLocation.EXTERNAL);
      expect(embedded.every((t) => t.dims.reduce((a, b) => a * b, 1) <= 64)).toBe(true);
      expect(model.graph.node.every((n) => PORTABLE_OPS.has(n.opType))).toBe(true);
    },
  );

  it('encoder: all checkpoint keys of patch_embed, enc_*, decoder_embed; decoder: the rest; each key once', () => {
    const enc = build(config, checkpoint, 'encoder').built.keys;
    const dec = build(config, checkpoint, 'decoder').built.keys;
    expect(enc.every((k) => /^(patch_embed|enc_blocks|enc_norm|decoder_embed)\./.test(k))).toBe(true);
    expect(dec.every((k) => /^(dec_blocks|dec_norm|pose_head)\./.test(k))).toBe(true);
    expect([...enc, ...dec].sort()).toEqual([...checkpoint.tensors.keys()].sort());
  });

  it('declares dynamic token dims: one session serves every resolution', () => {
    const dims = (m: Model, io: 'input' | 'output') =>
      Object.fromEntries(
        m.graph[io].map((v) => [v.name, v.type.tensorType.shape.dim.map((d) => d.dimParam || d.dimValue)]),
      );
    expect(dims(build(config, checkpoint, 'encoder').model, 'input')).toEqual({
      image: [1, 3, 'height', 'width'],
      rope_cos: ['num_tokens', 32],
      rope_sin: ['num_tokens', 32],
    });
    const dec = build(config, checkpoint, 'decoder').model;
    expect(dims(dec, 'input')).toEqual({
      tokens1: [1, 'num_tokens1', 96],
      rope_cos1: ['num_tokens1', 24],
      rope_sin1: ['num_tokens1', 24],
      tokens2: [1, 'num_tokens2', 96],
      rope_cos2: ['num_tokens2', 24],
      rope_sin2: ['num_tokens2', 24],
    });
    expect(dims(dec, 'output')).toEqual({ rot9_1: [1, 9], t_1: [1, 3], rot9_2: [1, 9], t_2: [1, 3] });
  });
});

describe('MultiHeadAttention variant', () => {
  it.each(['encoder', 'decoder'] as const)(
    '%s: one com.microsoft MultiHeadAttention per attention, no Softmax',
    (which) => {
      const config = { ...DEFAULT_RELOC3R_CONFIG };
      const { model } = build(config, syntheticCheckpoint(config, 'F32'), which, 'mha');
      const ops = model.graph.node.map((n) => n.opType);
      const expected = which === 'encoder' ? config.encDepth : config.decDepth * 2 * 2; // 2 streams x (self + cross)
      expect(ops.filter((o) => o === 'MultiHeadAttention').length).toBe(expected);
      expect(ops).not.toContain('Softmax');
      expect(model.opsetImport).toContainEqual({ domain: 'com.microsoft', version: 1 });
      expect(build(config, syntheticCheckpoint(config, 'F32'), which).model.opsetImport).toEqual([
        { domain: '', version: 20 },
      ]);
    },
  );
});

describe('graphs of the full-size architecture (built from a header alone)', () => {
  it.each(['F32', 'F16', 'BF16'] as const)(
    '%s: builds both graphs; half-precision weights get exactly one Cast each',
    (dtype) => {
      const config = { ...DEFAULT_RELOC3R_CONFIG };
      const ck = syntheticCheckpoint(config, dtype);
      for (const which of ['encoder', 'decoder'] as const) {
        const { built, model } = build(config, ck, which);
        expect(built.model.byteLength).toBeLessThan(2_000_000); // graph only; 1.7 GB of weights stay in the file
        for (const key of built.keys) {
          const uses = consumers(model, key);
          if (dtype === 'F32') {
            expect(uses.every(({ n }) => n.opType in WEIGHT_SLOTS)).toBe(true);
          } else {
            expect(uses.map(({ n }) => n.opType)).toEqual(['Cast']);
            expect(uses[0].n.attribute[0].i).toBe(onnx.TensorProto.DataType.FLOAT);
          }
        }
      }
      const enc = build(config, ck, 'encoder').built.keys.length;
      const dec = build(config, ck, 'decoder').built.keys.length;
      expect(enc + dec).toBe(606);
    },
  );
});

describe('pose head 1x1 convs as Gemm (full-size architecture)', () => {
  it('each res_conv weight is reshaped once to [out, in] and feeds Gemm(transB=1) of both views; no Conv left', () => {
    const config = { ...DEFAULT_RELOC3R_CONFIG };
    const { built, model } = build(config, syntheticCheckpoint(config, 'F32'), 'decoder');
    const convKeys = built.keys.filter((k) => /^pose_head\.res_conv\..*\.weight$/.test(k));
    expect(convKeys.length).toBe(6);
    const outputsOf = (n: Model['graph']['node'][number]) => (n as { output?: string[] }).output ?? [];
    for (const key of convKeys) {
      const uses = consumers(model, key);
      expect(uses.map(({ n, slot }) => `${n.opType}[${slot}]`)).toEqual(['Reshape[0]']);
      const viewed = consumers(model, outputsOf(uses[0].n)[0]);
      expect(viewed.map(({ n, slot }) => `${n.opType}[${slot}]`)).toEqual(['Gemm[1]', 'Gemm[1]']);
      for (const { n } of viewed) expect(n.attribute).toContainEqual(expect.objectContaining({ name: 'transB', i: 1 }));
    }
    const reshapedWeights = model.graph.node.filter((n) => n.opType === 'Reshape' && built.keys.includes(n.input[0]));
    expect(reshapedWeights.map((n) => n.input[0]).sort()).toEqual([...convKeys].sort());
    expect(model.graph.node.map((n) => n.opType)).not.toContain('Conv');
  });
});

describe('int8 (q8) graphs (full-size architecture)', () => {
  /** The F32 synthetic checkpoint with every q8 Linear weight made I8 [in, out] plus its F32 scale. */
  function syntheticQ8(config: Reloc3rConfig): Checkpoint {
    const ck = syntheticCheckpoint(config, 'F32');
    let at = Math.max(...[...ck.tensors.values()].map((t) => t.byteOffset + t.byteLength));
    for (const [key, t] of [...ck.tensors]) {
      if (!isQuantizedLinearKey(key)) continue;
      const [outDim, inDim] = t.shape;
      ck.tensors.set(key, { key, dtype: 'I8', shape: [inDim, outDim], byteOffset: at, byteLength: outDim * inDim });
      at += outDim * inDim;
      const scale = q8ScaleKey(key);
      ck.tensors.set(scale, { key: scale, dtype: 'F32', shape: [outDim], byteOffset: at, byteLength: 4 * outDim });
      at += 4 * outDim;
    }
    return { tensors: ck.tensors, dtypes: ['F32', 'I8'] };
  }

  it('Linear layers are DynamicQuantizeMatMul and their GELU is FastGelu; fp32 graphs keep exact Gelu-20', () => {
    const config = { ...DEFAULT_RELOC3R_CONFIG };
    const count = (m: Model, op: string) => m.graph.node.filter((n) => n.opType === op).length;
    const mlps = { encoder: config.encDepth, decoder: 2 * config.decDepth };
    for (const which of ['encoder', 'decoder'] as const) {
      const q8 = build(config, syntheticQ8(config), which).model;
      expect(count(q8, 'FastGelu')).toBe(mlps[which]);
      expect(count(q8, 'Gelu')).toBe(0);
      expect(count(q8, 'DynamicQuantizeMatMul')).toBeGreaterThan(0);
      const fp32 = build(config, syntheticCheckpoint(config, 'F32'), which).model;
      expect(count(fp32, 'Gelu')).toBe(mlps[which]);
      expect(count(fp32, 'FastGelu')).toBe(0);
      for (const n of fp32.graph.node.filter((x) => x.opType === 'Gelu'))
        expect(n.attribute).toContainEqual(expect.objectContaining({ name: 'approximate' }));
    }
  });

  it("int8 weights enter as uint8 + zero point 128 by default (exact u8·u8 kernels), as stored with 'signed'", () => {
    const config = { ...DEFAULT_RELOC3R_CONFIG };
    const q8 = syntheticQ8(config);
    const int8Keys = [...q8.tensors.values()].filter((t) => t.dtype === 'I8').map((t) => t.key);
    for (const which of ['encoder', 'decoder'] as const) {
      for (const form of [undefined, 'unsigned', 'signed'] as const) {
        const m = build(config, q8, which, 'plain', 'float32', form).model;
        const producer = new Map(m.graph.node.flatMap((n) => n.output.map((o) => [o, n] as const)));
        const initializer = new Map(m.graph.initializer.map((t) => [t.name, t]));
        const matmuls = m.graph.node.filter((n) => n.opType === 'DynamicQuantizeMatMul');
        expect(matmuls.length).toBeGreaterThan(0);
        for (const n of matmuls) {
          const [, weight, , zeroPoint] = n.input;
          if (form === 'signed') {
            expect(int8Keys).toContain(weight);
            expect(zeroPoint).toBe('');
            continue;
          }
          // Cast(int8 -> int32), Add 128, Cast(-> uint8) on the stored int8 initializer: constant-folded by ORT.
          const toU8 = producer.get(weight)!;
          expect(toU8.opType).toBe('Cast');
          expect(toU8.attribute).toContainEqual(expect.objectContaining({ name: 'to', i: 2 }));
          const add = producer.get(toU8.input[0])!;
          expect(add.opType).toBe('Add');
          expect(initializer.get(add.input[1])?.int32Data).toEqual([128]);
          const widen = producer.get(add.input[0])!;
          expect(widen.opType).toBe('Cast');
          expect(int8Keys).toContain(widen.input[0]);
          const zp = initializer.get(zeroPoint);
          expect(zp?.dataType).toBe(2); // UINT8
          expect([...(zp?.rawData ?? [])]).toEqual([128]);
        }
        // One uint8 copy per stored weight, though both decoder views use each block's weights.
        const shifts = m.graph.node.filter((n) => n.opType === 'Cast' && int8Keys.includes(n.input[0]));
        expect(shifts.length).toBe(form === 'signed' ? 0 : new Set(matmuls.map((n) => n.input[1])).size);
        expect(new Set(shifts.map((n) => n.input[0])).size).toBe(shifts.length);
      }
    }
  });
});

describe('encoder split into sessions over block ranges (full-size architecture)', () => {
  it('splits 24 blocks into near-equal consecutive ranges and refuses impossible counts', () => {
    expect(encoderBlockRanges(24, 2)).toEqual([
      { from: 0, to: 12 },
      { from: 12, to: 24 },
    ]);
    expect(encoderBlockRanges(24, 5).map((r) => r.to - r.from)).toEqual([5, 5, 4, 5, 5]);
    expect(encoderBlockRanges(24, 1)).toEqual([{ from: 0, to: 24 }]);
    expect(() => encoderBlockRanges(24, 25)).toThrow(/from 1 to the encoder depth 24/);
  });

  it('parts chain the hidden stream from the image to the tokens and together read exactly the whole encoder keys', () => {
    const config = { ...DEFAULT_RELOC3R_CONFIG };
    const ck = syntheticCheckpoint(config, 'F32');
    const opts = {
      computeType: 'float32' as const,
      layout: (keys: readonly string[]) => planWeightLayout(ck, keys, 'whole-file', 'model.safetensors'),
    };
    const whole = buildEncoderGraph(config, ck, opts);
    const parts = encoderBlockRanges(config.encDepth, 3).map((r) => buildEncoderGraph(config, ck, opts, r));
    const io = parts.map((p) => {
      const m = decode(p.model);
      return [m.graph.input.map((i) => i.name), m.graph.output.map((o) => o.name)];
    });
    expect(io).toEqual([
      [['image', 'rope_cos', 'rope_sin'], ['enc_hidden_out']],
      [['rope_cos', 'rope_sin', 'enc_hidden_in'], ['enc_hidden_out']],
      [['rope_cos', 'rope_sin', 'enc_hidden_in'], ['tokens']],
    ]);
    const keys = parts.map((p) => p.keys);
    expect(keys.flat().sort()).toEqual([...whole.keys].sort());
    expect(keys[0]).toContain('patch_embed.proj.weight');
    expect(keys[0]).toContain('enc_blocks.7.mlp.fc2.weight');
    expect(keys[0]).not.toContain('enc_blocks.8.attn.qkv.weight');
    expect(keys[2]).toContain('enc_norm.weight');
    expect(keys[2]).toContain('decoder_embed.weight');
    expect(() => buildEncoderGraph(config, ck, opts, { from: 12, to: 25 })).toThrow(/not within 0..24/);
    expect(() => buildEncoderGraph(config, ck, { ...opts, ropeInGraph: true }, { from: 0, to: 12 })).toThrow(
      /ropeInGraph needs the whole encoder/,
    );
  });
});

describe('float16 compute graphs (for WebGPU with shader-f16)', () => {
  const config = { ...DEFAULT_RELOC3R_CONFIG };
  const inF32 = (key: string) => /^(pose_head|dec_norm)\./.test(key);
  const producer = (model: Model, value: string) =>
    model.graph.node.find((n) => (n as { output?: string[] }).output?.includes(value));

  it.each(['F16', 'F32'] as const)(
    '%s weights: dec_norm and the pose head take float32 weights, everything else float16',
    (dtype) => {
      const ck = syntheticCheckpoint(config, dtype);
      for (const which of ['encoder', 'decoder'] as const) {
        const { built, model } = build(config, ck, which, 'plain', 'float16');
        for (const key of built.keys) {
          const uses = consumers(model, key);
          const want = inF32(key) ? onnx.TensorProto.DataType.FLOAT : onnx.TensorProto.DataType.FLOAT16;
          const stored = dtype === 'F16' ? onnx.TensorProto.DataType.FLOAT16 : onnx.TensorProto.DataType.FLOAT;
          if (want === stored) {
            expect(
              uses.every(({ n }) => n.opType in WEIGHT_SLOTS),
              key,
            ).toBe(true);
          } else {
            expect(
              uses.map(({ n }) => n.opType),
              key,
            ).toEqual(['Cast']);
            expect(uses[0].n.attribute[0].i, key).toBe(want);
          }
        }
      }
    },
  );

  it('scales q by 1/sqrt(head_dim) before q·kᵀ in float16 (1/8, exact), after it in float32 (the reference order)', () => {
    const ck = syntheticCheckpoint(config, 'F16');
    for (const which of ['encoder', 'decoder'] as const) {
      const f16 = build(config, ck, which, 'plain', 'float16').model;
      const softmaxes = f16.graph.node.filter((n) => n.opType === 'Softmax');
      expect(softmaxes.length).toBe(which === 'encoder' ? config.encDepth : config.decDepth * 4);
      for (const sm of softmaxes) {
        const scores = producer(f16, sm.input[0])!;
        expect(scores.opType).toBe('MatMul');
        const scaled = producer(f16, scores.input[0])!;
        expect(scaled.opType).toBe('Mul');
        const c = f16.graph.initializer.find((t) => t.name === scaled.input[1]) as
          { dataType: number; dims: number[]; rawData: Uint8Array } | undefined;
        expect(c?.dataType).toBe(onnx.TensorProto.DataType.FLOAT16);
        expect(c?.dims).toEqual([]);
        expect(new DataView(c!.rawData.buffer, c!.rawData.byteOffset).getUint16(0, true)).toBe(0x3000); // 0.125
      }
      const f32 = build(config, syntheticCheckpoint(config, 'F32'), which).model;
      for (const sm of f32.graph.node.filter((n) => n.opType === 'Softmax')) {
        const mul = producer(f32, sm.input[0])!;
        expect(mul.opType).toBe('Mul');
        expect(producer(f32, mul.input[0])!.opType).toBe('MatMul');
      }
    }
  });

  it('decoder: the f16 stream is cast to float32 once per view, before dec_norm', () => {
    const { model } = build(config, syntheticCheckpoint(config, 'F16'), 'decoder', 'plain', 'float16');
    // F16-stored dec_norm.weight reaches its LayerNorms through one Cast to float32.
    const decNorms = model.graph.node.filter(
      (n) => n.opType === 'LayerNormalization' && producer(model, n.input[1])?.input[0] === 'dec_norm.weight',
    );
    expect(decNorms).toHaveLength(2);
    for (const ln of decNorms) {
      const cast = producer(model, ln.input[0])!;
      expect(cast.opType).toBe('Cast');
      expect(cast.attribute[0].i).toBe(onnx.TensorProto.DataType.FLOAT);
    }
  });
});
