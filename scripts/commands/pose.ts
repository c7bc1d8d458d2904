import { summarizePose } from '../../src/node.ts';
import { CliError, parseCommandArgs, writeJson, type CliCommand } from '../cli-support.ts';
import {
  DTYPE_HELP,
  DTYPE_OPTION,
  helpRow,
  MODEL_HELP,
  MODEL_OPTION,
  parseDtype,
  parseRuntime,
  parseRes,
  parseThreads,
  requireModel,
  RES_HELP,
  RES_OPTION,
  RUNTIME_HELP,
  RUNTIME_OPTION,
  THREADS_HELP,
  THREADS_OPTION,
} from '../cli-options.ts';
import { loadModelForCommand } from '../load-model.ts';

const usage = `reloc3r pose IMG1 IMG2 --model PATH_OR_URL [--res 224|512] [--dtype fp32|fp16|q8] [--runtime node|web]
       [--threads N] [--json]

Relative camera pose of IMG2 with respect to IMG1 (Reloc3r; onnxruntime-node CPU, or --runtime web).

${helpRow('--model', 11, MODEL_HELP)}
${helpRow('--res', 11, RES_HELP)}
${helpRow('--dtype', 11, DTYPE_HELP)}
${helpRow('--runtime', 11, RUNTIME_HELP)}
${helpRow('--threads', 11, THREADS_HELP)}
  --json     print exactly one JSON object on stdout:
             {T_1from2, T_2from1 (4x4 row-major, translation as the network outputs it),
              inputShape1, inputShape2 ([H, W]), model, resolution, dtype, backend, timingsMs}

T_1from2 maps camera-2 coordinates into camera 1 (the reference's "pose2to1", the view-2 head);
T_2from1 is the view-1 head. Their disagreement is a free uncertainty signal.`;

function fmtVec(v: number[]): string {
  return `[${v.map((x) => x.toFixed(4)).join(', ')}]`;
}

export const command: CliCommand = {
  name: 'pose',
  summary: 'relative pose of two images (T_1from2, T_2from1)',
  usage,
  async run(argv) {
    const parsed = parseCommandArgs('pose', argv, {
      allowPositionals: true,
      options: {
        ...MODEL_OPTION,
        ...RES_OPTION,
        ...DTYPE_OPTION,
        ...RUNTIME_OPTION,
        ...THREADS_OPTION,
        json: { type: 'boolean', default: false },
      },
    });
    const { values, positionals } = parsed;
    if (positionals.length !== 2) throw new CliError('expected two images: reloc3r pose IMG1 IMG2 --model PATH', 2);
    const model = requireModel(values.model);
    const resolution = parseRes(values.res);
    const dtype = parseDtype(values.dtype);
    const runtime = parseRuntime(values.runtime);
    const numThreads = parseThreads(values.threads);

    const tStart = performance.now();
    const reloc3r = await loadModelForCommand(model, { runtime, dtype, threads: numThreads });
    const info = reloc3r.info;
    try {
      const result = await reloc3r.relativePose(positionals[0], positionals[1], { resolution });
      const tEnd = performance.now();
      if (values.json) {
        writeJson({
          T_1from2: result.T_1from2,
          T_2from1: result.T_2from1,
          inputShape1: result.inputShape1,
          inputShape2: result.inputShape2,
          model: info.label,
          config: info.configFrom,
          resolution,
          dtype,
          weightDtypes: info.weightDtypes,
          computeType: info.computeType,
          backend: `${info.runtime}/${info.device}`,
          timingsMs: {
            preprocess: result.timingsMs.prepare,
            sessionCreate: info.sessionMs,
            encode1: result.timingsMs.encode1,
            encode2: result.timingsMs.encode2,
            decode: result.timingsMs.decode,
            total: tEnd - tStart,
          },
        });
      } else {
        const s = summarizePose(result.T_1from2);
        const d = result.headDisagreementDeg;
        process.stdout.write(
          [
            `camera 2 relative to camera 1 (T_1from2, OpenCV axes: x right, y down, z forward)`,
            `  rotation     ${s.rotationDeg.toFixed(2)} deg about axis ${fmtVec(s.axis)}`,
            `  translation  direction ${fmtVec(s.translationDirection)} (scale unknown: the network predicts a direction)`,
            `  heads agree  within ${d.rotationDeg.toFixed(2)} deg rotation, ${d.translationDeg.toFixed(2)} deg translation (T_1from2 vs inv(T_2from1))`,
            `  inputs       ${result.inputShape1.join('x')} and ${result.inputShape2.join('x')} (HxW), ${resolution} mode, ${dtype} weights (${info.computeType} compute), ${info.runtime} ${info.device}`,
            `  time         encode ${(result.timingsMs.encode1 + result.timingsMs.encode2).toFixed(0)} ms, decode ${result.timingsMs.decode.toFixed(0)} ms`,
          ].join('\n') + '\n',
        );
      }
      return 0;
    } finally {
      await reloc3r.dispose();
    }
  },
};
