/**
 * Micro-benchmark for the int8 weight path: a chain of ViT-L MLP matmuls ([N x 1024] x [1024 x 4096], then
 * [N x 4096] x [4096 x 1024], repeated), built four ways and timed in onnxruntime-web WASM (in Node) and
 * onnxruntime-node, rounds alternating between the forms:
 *   fp32   Gemm(transB=1) on the stored [out, in] fp32 weight (what the fp32 graphs do)
 *   dqmm   com.microsoft DynamicQuantizeMatMul (activations quantized per tensor at run time, int8 weight [in, out])
 *   mmi    DynamicQuantizeLinear -> MatMulInteger -> Cast -> Mul(scales) -> Add(bias)
 *   qdq    DequantizeLinear(int8 weight, per-column scale) -> MatMul -> Add (weight-only QDQ)
 * Prints GFLOP/s (fp32-equivalent: 2·N·K·M per matmul) and each form's max error against fp32.
 * `reloc3r bench int8-matmul [--tokens 196] [--pairs 2] [--rounds 5] [--threads 1] [--runtime web|node]`.
 */
import { ElemType, OnnxGraphBuilder } from '../../src/model/graph/onnx-builder.ts';
import { quantizeLinearWeight } from '../../src/checkpoint/quantize-int8.ts';
import type { OrtRuntime } from '../../src/model/runtime/types.ts';
import { seededRandom } from '../../src/eval/seeded-random.ts';
import { CliError, parseCommandArgs } from '../cli-support.ts';

type Form = 'fp32' | 'dqmm' | 'mmi' | 'qdq';
const FORMS: Form[] = ['fp32', 'dqmm', 'mmi', 'qdq'];

const C = 1024;
const H = 4096;

interface Layer {
  w: Float32Array; // [out, in]
  b: Float32Array;
  outDim: number;
  inDim: number;
}

const positive = (name: string, v: string): number => {
  const n = Number(v);
  if (!Number.isInteger(n) || n < 1) throw new CliError(`--${name} must be a positive integer, got '${v}'`, 2);
  return n;
};

export async function runBenchInt8Matmul(argv: string[]): Promise<number> {
  const { values } = parseCommandArgs('bench int8-matmul', argv, {
    options: {
      tokens: { type: 'string', default: '196' },
      pairs: { type: 'string', default: '2' },
      rounds: { type: 'string', default: '5' },
      threads: { type: 'string', default: '1' },
      runtime: { type: 'string', default: 'web' },
    },
  });
  if (values.runtime !== 'web' && values.runtime !== 'node') throw new CliError('--runtime must be web or node', 2);
  const N = positive('tokens', values.tokens);
  const PAIRS = positive('pairs', values.pairs);
  const ROUNDS = positive('rounds', values.rounds);
  const THREADS = positive('threads', values.threads);
  const rand = seededRandom(7);
  const gauss = () => Math.sqrt(-2 * Math.log(1 - rand())) * Math.cos(2 * Math.PI * rand());
  function layer(outDim: number, inDim: number): Layer {
    const w = new Float32Array(outDim * inDim).map(() => gauss() * 0.02);
    const b = new Float32Array(outDim).map(() => gauss() * 0.01);
    return { w, b, outDim, inDim };
  }
  const layers: Layer[] = [];
  for (let i = 0; i < PAIRS; i++) layers.push(layer(H, C), layer(C, H));

  function build(form: Form): { model: Uint8Array; data: Uint8Array } {
    const g = new OnnxGraphBuilder(`chain_${form}`);
    const chunks: Uint8Array[] = [];
    let at = 0;
    const ext = (name: string, elem: ElemType, dims: number[], bytes: Uint8Array): string => {
      const v = g.externalInitializer(name, elem, dims, { location: 'w.bin', offset: at, length: bytes.byteLength });
      chunks.push(bytes);
      at += bytes.byteLength;
      const pad = (8 - (at % 8)) % 8;
      chunks.push(new Uint8Array(pad));
      at += pad;
      return v;
    };
    const asBytes = (a: ArrayBufferView) => new Uint8Array(a.buffer, a.byteOffset, a.byteLength);
    let x = g.input('x', ElemType.FLOAT, [N, C]);
    layers.forEach((l, i) => {
      const bias = ext(`b${i}`, ElemType.FLOAT, [l.outDim], asBytes(l.b));
      if (form === 'fp32') {
        const w = ext(`w${i}`, ElemType.FLOAT, [l.outDim, l.inDim], asBytes(l.w));
        x = g.node('Gemm', [x, w, bias], { transB: 1 });
        return;
      }
      const q = quantizeLinearWeight(l.w, l.outDim, l.inDim);
      const wq = ext(`wq${i}`, ElemType.INT8, [l.inDim, l.outDim], asBytes(q.values));
      const scale = ext(`ws${i}`, ElemType.FLOAT, [l.outDim], asBytes(q.scales));
      if (form === 'dqmm') {
        x = g.node('DynamicQuantizeMatMul', [x, wq, scale, '', bias], {}, 'com.microsoft');
      } else if (form === 'mmi') {
        const [xq, xs, xz] = g.nodeN('DynamicQuantizeLinear', [x], 3);
        const acc = g.node('MatMulInteger', [xq, wq, xz]);
        const scaled = g.node('Mul', [g.node('Cast', [acc], { to: ElemType.FLOAT }), g.node('Mul', [xs, scale])]);
        x = g.node('Add', [scaled, bias]);
      } else {
        const wf = g.node('DequantizeLinear', [wq, scale], { axis: 1 });
        x = g.node('Add', [g.node('MatMul', [x, wf]), bias]);
      }
    });
    g.output(x, 'y', ElemType.FLOAT, [N, C]);
    const data = new Uint8Array(at);
    let o = 0;
    for (const c of chunks) {
      data.set(c, o);
      o += c.byteLength;
    }
    return { model: g.toModelBytes(), data };
  }

  async function runtimeFor(kind: string, threads: number): Promise<OrtRuntime> {
    if (kind === 'node') return (await import('../../src/model/runtime/ort-node.ts')).ortNodeRuntime;
    return (await import('../../src/model/runtime/ort-web.ts')).createOrtWebRuntime({ numThreads: threads });
  }

  const runtime = await runtimeFor(values.runtime, THREADS);
  const backend = values.runtime === 'node' ? 'cpu' : 'wasm';
  const input = new Float32Array(N * C).map(() => gauss());
  const sessions = new Map<Form, Awaited<ReturnType<OrtRuntime['createSession']>>>();
  for (const form of FORMS) {
    const { model, data } = build(form);
    const t0 = performance.now();
    sessions.set(form, await runtime.createSession(model, [{ path: 'w.bin', data }], { backend, numThreads: THREADS }));
    console.error(`${form}: session ${(performance.now() - t0).toFixed(0)} ms`);
  }
  const outputs = new Map<Form, Float32Array>();
  const times = new Map<Form, number[]>(FORMS.map((f) => [f, []]));
  for (let r = 0; r <= ROUNDS; r++) {
    for (const form of FORMS) {
      const s = sessions.get(form)!;
      const t0 = performance.now();
      const out = await s.run({ x: runtime.float32(input, [N, C]) });
      const ms = performance.now() - t0;
      if (r === 0) outputs.set(form, out.y.data as Float32Array);
      else times.get(form)!.push(ms);
    }
  }
  const flops = layers.reduce((a, l) => a + 2 * N * l.inDim * l.outDim, 0);
  const ref = outputs.get('fp32')!;
  const refMax = ref.reduce((m, v) => Math.max(m, Math.abs(v)), 0);
  const median = (a: number[]) => [...a].sort((p, q) => p - q)[Math.floor(a.length / 2)];
  const fp32Ms = median(times.get('fp32')!);
  console.log(
    `${runtime.name} ${backend}, ${THREADS} thread(s), N=${N}, ${layers.length} matmuls 1024<->4096, ${ROUNDS} alternating rounds`,
  );
  console.log('form  median ms  GFLOP/s  vs fp32  max |err| / max |y|');
  for (const form of FORMS) {
    const ms = median(times.get(form)!);
    const out = outputs.get(form)!;
    let err = 0;
    for (let i = 0; i < out.length; i++) err = Math.max(err, Math.abs(out[i] - ref[i]));
    console.log(
      `${form.padEnd(5)} ${ms.toFixed(1).padStart(9)}  ${(flops / ms / 1e6).toFixed(1).padStart(7)}  ${(fp32Ms / ms).toFixed(2).padStart(6)}x  ${(err / refMax).toExponential(2)}`,
    );
  }
  for (const s of sessions.values()) await s.release();
  return 0;
}
