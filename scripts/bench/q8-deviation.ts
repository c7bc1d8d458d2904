/**
 * How far the int8 (q8) weights move the pose from fp32: converts a checkpoint to q8 (streaming, into a temp
 * folder), runs the golden reloc3r-small input tensors through both (one model loaded at a time), and prints
 * per case the rotation and translation-direction angles between fp32 and q8 for both heads, in degrees.
 * Works on any checkpoint with patch size 16 (the golden small model, a full-size random checkpoint).
 *
 * `reloc3r bench q8-deviation --model model.safetensors [--runtime node|web] [--threads N]
 *    [--cases case-224,case-512x384] [--rounds N] [--json]`
 * --rounds N also times the whole pair of the first case, fp32 and q8 both loaded, N rounds alternating.
 */
import { mkdtemp, readFile, readdir, rm, stat } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { poseDifferenceDeg } from '../../src/geometry/pose-summary.ts';
import type { Mat4Rows } from '../../src/geometry/mat4.ts';
import { fileByteWriter } from '../../src/checkpoint/convert-fp16-node.ts';
import { convertCheckpointToQ8 } from '../../src/checkpoint/convert-q8.ts';
import { openFileSource } from '../../src/checkpoint/file-source-node.ts';
import { readWeightIndex } from '../../src/checkpoint/read-weight-index.ts';
import { DEFAULT_RELOC3R_CONFIG, parseReloc3rConfig, type Reloc3rConfig } from '../../src/model/config.ts';
import { Reloc3rModel } from '../../src/model/reloc3r-model.ts';
import type { OrtRuntime } from '../../src/model/runtime/types.ts';
import { transformsFromPrediction } from '../../src/pipeline/relative-pose.ts';
import { parseNpy } from '../eval/npz.ts';
import { CliError, parseCommandArgs } from '../cli-support.ts';

interface Input {
  name: string;
  images: { data: Float32Array; height: number; width: number }[];
}

export async function runBenchQ8Deviation(argv: string[]): Promise<number> {
  const { values } = parseCommandArgs('bench q8-deviation', argv, {
    options: {
      model: { type: 'string' },
      runtime: { type: 'string', default: 'node' },
      threads: { type: 'string' },
      cases: { type: 'string' },
      json: { type: 'boolean', default: false },
      rounds: { type: 'string', default: '0' },
    },
  });
  if (!values.model) throw new CliError('--model PATH is required (see reloc3r bench q8-deviation --help)', 2);
  if (values.runtime !== 'node' && values.runtime !== 'web') throw new CliError('--runtime must be node or web', 2);
  const here = dirname(fileURLToPath(import.meta.url));
  const goldenDir = resolve(here, '../../../shared/golden/reloc3r-small');
  const numThreads = values.threads === undefined ? undefined : Number(values.threads);

  async function goldenInputs(): Promise<Input[]> {
    const image = async (p: string) => {
      const a = parseNpy(new Uint8Array(await readFile(join(goldenDir, p))), p);
      return { data: Float32Array.from(a.values as number[]), height: a.shape[2], width: a.shape[3] };
    };
    const folders = (await readdir(goldenDir)).filter((n) => n.startsWith('case-')).sort();
    const wanted = values.cases?.split(',');
    const out: Input[] = [];
    for (const name of folders) {
      if (wanted && !wanted.includes(name)) continue;
      // The mixed case has no image files of its own (golden/README.md): 512x384 view 1, portrait view 2.
      const [a, b] =
        name === 'case-mixed-landscape-portrait'
          ? ['case-512x384/img1.npy', 'case-portrait-384x512/img2.npy']
          : [`${name}/img1.npy`, `${name}/img2.npy`];
      out.push({ name, images: [await image(a), await image(b)] });
    }
    return out;
  }

  async function runtime(): Promise<OrtRuntime> {
    if (values.runtime === 'web')
      return (await import('../../src/model/runtime/ort-web.ts')).createOrtWebRuntime({ numThreads: numThreads ?? 1 });
    return (await import('../../src/model/runtime/ort-node.ts')).ortNodeRuntime;
  }

  async function load(rt: OrtRuntime, file: string, config: Reloc3rConfig): Promise<Reloc3rModel> {
    const src = await openFileSource(file);
    try {
      const index = await readWeightIndex(src);
      return await Reloc3rModel.create({
        runtime: rt,
        config,
        index,
        weights: src,
        backend: values.runtime === 'web' ? 'wasm' : 'cpu',
        numThreads,
      });
    } finally {
      await src.close();
    }
  }

  async function pair(model: Reloc3rModel, c: Input): Promise<{ T_1from2: Mat4Rows; T_2from1: Mat4Rows }> {
    const [e1, e2] = [await model.encode(...args(c, 0)), await model.encode(...args(c, 1))];
    return transformsFromPrediction(await model.decode(e1, e2));
  }

  async function poses(
    rt: OrtRuntime,
    file: string,
    config: Reloc3rConfig,
    inputs: Input[],
  ): Promise<{ T_1from2: Mat4Rows; T_2from1: Mat4Rows }[]> {
    const model = await load(rt, file, config);
    try {
      const out = [];
      for (const c of inputs) out.push(await pair(model, c));
      return out;
    } finally {
      await model.dispose();
    }
  }

  /** Whole-pair time of fp32 and q8 on the first case, both models loaded, rounds alternating fp32 / q8. */
  async function timePairs(rt: OrtRuntime, files: [string, string], config: Reloc3rConfig, c: Input, rounds: number) {
    const create: number[] = [];
    const models: Reloc3rModel[] = [];
    for (const f of files) {
      const t0 = performance.now();
      models.push(await load(rt, f, config));
      create.push(performance.now() - t0);
    }
    const ms: [number[], number[]] = [[], []];
    try {
      for (let r = 0; r <= rounds; r++) {
        for (const i of [0, 1]) {
          const t0 = performance.now();
          await pair(models[i], c);
          if (r > 0) ms[i].push(performance.now() - t0); // round 0 warms up
        }
      }
    } finally {
      for (const m of models) await m.dispose();
    }
    const median = (a: number[]) => {
      const s = [...a].sort((p, q) => p - q);
      const m = Math.floor(s.length / 2);
      return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2;
    };
    const ratios = ms[1].map((q, k) => q / ms[0][k]);
    return {
      case: c.name,
      rounds,
      sessionCreateMs: { fp32: create[0], q8: create[1] },
      pairMs: { fp32: median(ms[0]), q8: median(ms[1]) },
      q8OverFp32: median(ratios),
    };
  }

  const args = (c: Input, i: number): [Float32Array, number, number] => [
    c.images[i].data,
    c.images[i].height,
    c.images[i].width,
  ];

  const modelPath = resolve(values.model);
  const configPath = join(dirname(modelPath), 'config.json');
  const config = (await stat(configPath).catch(() => null))
    ? parseReloc3rConfig(JSON.parse(await readFile(configPath, 'utf8')))
    : { ...DEFAULT_RELOC3R_CONFIG };
  const inputs = await goldenInputs();
  const rt = await runtime();
  const dir = await mkdtemp(join(tmpdir(), 'reloc3r-q8-'));
  try {
    const q8Path = join(dir, 'model.safetensors');
    const src = await openFileSource(modelPath);
    const t0 = performance.now();
    const report = await convertCheckpointToQ8(src, await fileByteWriter(q8Path)).finally(() => src.close());
    const convertMs = performance.now() - t0;
    const fp32 = await poses(rt, modelPath, config, inputs);
    const q8 = await poses(rt, q8Path, config, inputs);
    const rounds = Number(values.rounds);
    const timing = rounds > 0 ? await timePairs(rt, [modelPath, q8Path], config, inputs[0], rounds) : null;
    const rows = inputs.map((c, i) => ({
      case: c.name,
      T_1from2: poseDifferenceDeg(fp32[i].T_1from2, q8[i].T_1from2),
      T_2from1: poseDifferenceDeg(fp32[i].T_2from1, q8[i].T_2from1),
    }));
    const summary = {
      model: modelPath,
      runtime: `${rt.name}/${values.runtime === 'web' ? 'wasm' : 'cpu'}`,
      inputBytes: report.inputBytes,
      q8Bytes: report.outputBytes,
      quantizedTensors: report.quantized,
      maxWeightError: report.maxAbsError,
      maxAbsWeight: report.maxAbsWeight,
      convertMs,
      cases: rows,
      timing,
    };
    if (values.json) {
      process.stdout.write(`${JSON.stringify(summary)}\n`);
    } else {
      const f = (x: number) => x.toFixed(3).padStart(7);
      console.log(
        `${modelPath} (${summary.runtime}): ${report.quantized} weights int8, ${(report.inputBytes / 1e6).toFixed(1)} -> ${(report.outputBytes / 1e6).toFixed(1)} MB, converted in ${(convertMs / 1000).toFixed(1)} s; max |W - dequant(W)| ${report.maxAbsError.toExponential(2)} (max |W| ${report.maxAbsWeight.toExponential(2)})`,
      );
      console.log('q8 vs fp32, degrees            T_1from2 rot  transl   T_2from1 rot  transl');
      for (const r of rows)
        console.log(
          `${r.case.padEnd(30)} ${f(r.T_1from2.rotationDeg)}  ${f(r.T_1from2.translationDeg)}      ${f(r.T_2from1.rotationDeg)}  ${f(r.T_2from1.translationDeg)}`,
        );
      if (timing)
        console.log(
          `whole pair ${timing.case}, ${rounds} alternating rounds: fp32 ${timing.pairMs.fp32.toFixed(0)} ms, q8 ${timing.pairMs.q8.toFixed(0)} ms, q8/fp32 ${timing.q8OverFp32.toFixed(2)} (median of per-round ratios); session create fp32 ${timing.sessionCreateMs.fp32.toFixed(0)} ms, q8 ${timing.sessionCreateMs.q8.toFixed(0)} ms`,
        );
    }
  } finally {
    await rm(dir, { recursive: true, force: true });
  }
  return 0;
}
