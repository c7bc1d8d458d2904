import { mkdir, writeFile } from 'node:fs/promises';
import { join } from 'node:path';
import { NOMINAL_FOV_DEG, nominalPinholeModel, writeColmapText } from '../../src/geometry/formats/colmap.ts';
import { writePosesJson } from '../../src/geometry/formats/poses-json.ts';
import { imageTimestamp, writeTum } from '../../src/geometry/formats/tum.ts';
import { translationOf } from '../../src/geometry/mat4.ts';
import { summarizePose } from '../../src/geometry/pose-summary.ts';
import { median } from '../../src/geometry/statistics.ts';
import { errorMessage } from '../../src/common/error-message.ts';
import { parseSamplingChoice, type SamplingChoice } from '../../src/pipeline/frame-sampling.ts';
import {
  LocalizeInputError,
  resolveKeyframes,
  type FrameLocalization,
  type LocalizeProgress,
} from '../../src/pipeline/localize.ts';
import { CliError, log, parseCommandArgs, writeJson, type CliCommand } from '../cli-support.ts';
import {
  DTYPE_HELP,
  DTYPE_OPTION,
  helpRow,
  KEYFRAMES_HELP,
  MODEL_HELP,
  MODEL_OPTION,
  parseDtype,
  parseRuntime,
  parseKeyframesOption,
  parseRes,
  parseThreads,
  requireModel,
  resolveKeyframeRefs,
  RES_HELP,
  RES_OPTION,
  RUNTIME_HELP,
  RUNTIME_OPTION,
  THREADS_HELP,
  THREADS_OPTION,
  type KeyframeRef,
} from '../cli-options.ts';
import { loadModelForCommand } from '../load-model.ts';
import { openFrameInput, type FrameInput } from '../video-frames-node.ts';

const usage = `reloc3r localize FRAMES_DIR_OR_VIDEO --model PATH_OR_URL [--res 224|512] [--keyframes first,last|I,J]
        [--seq] [--baseline METRES] [--frames N | --fps F] [--json] [--tum PATH] [--colmap DIR]
        [--poses-json PATH] [--frames-out DIR] [--threads N] [--dtype fp32|fp16|q8] [--runtime node|web]
        [--quiet]

Camera pose of every frame of a video (or a folder of images) against two keyframes (Reloc3r visual
localization, the reference video demo; onnxruntime-node CPU, or --runtime web).

  FRAMES_DIR_OR_VIDEO  a folder of images (all of them, natural name order) or a video (through ffmpeg)
${helpRow('--model', 13, MODEL_HELP)}
${helpRow('--res', 13, RES_HELP)}
${helpRow('--keyframes', 13, `the two database frames A,B among the used frames: ${KEYFRAMES_HELP} (default first,last). World = camera A; B is placed at the network's T_AfromB.`)}
  --seq        also use the previously localized frame as a third database view (the demo's seq mode)
  --baseline   distance A-B in metres (default: 1, a unit baseline; the network has no metric scale)
  --frames N | --fps F   video sampling (default: the reference's, step = ceil(n/30), last frame dropped)
  --json       print exactly one JSON object on stdout:
               {"frames": [{"index", "name", "sourceIndex", "role", "camToWorld" (4x4 row-major, OpenCV
                axes), "degenerate", "conditioning", "database"}], "keyframes": [I, J], "mode", "baseline", ...}
               frames lists every frame in order, keyframes included (A = identity)
  --tum PATH   write the trajectory as TUM text (timestamp tx ty tz qx qy qz qw, camera-to-world)
  --colmap DIR write cameras.txt, images.txt, points3D.txt (intrinsics nominal: ${NOMINAL_FOV_DEG} deg on the long side)
  --poses-json PATH   write the project's poses JSON (camToWorld per frame, keyframe/degenerate flags)
  --frames-out DIR    keep the extracted video frames in DIR (default: a temp folder, removed at the end)
${helpRow('--threads', 13, THREADS_HELP)}
${helpRow('--dtype', 13, DTYPE_HELP)}
${helpRow('--runtime', 13, RUNTIME_HELP)}
  --quiet      no per-frame progress on stderr

Progress (one line per frame, with an ETA) goes to stderr. A frame flagged degenerate has rays that are
nearly parallel or collinear (e.g. on the line through the keyframes): its position is unreliable.
Ctrl-C cancels between network passes.`;

/** --keyframes against `count` frames: the shared grammar, then the localization's own checks. */
function keyframesOf(value: string, refs: readonly [KeyframeRef, KeyframeRef], count: number): [number, number] {
  try {
    return resolveKeyframes(count, resolveKeyframeRefs(refs, count));
  } catch (e) {
    if (e instanceof LocalizeInputError) throw new CliError(`--keyframes ${value}: ${e.message}`, 2);
    throw e;
  }
}

function parseBaseline(value: string | undefined): number | undefined {
  if (value === undefined) return undefined;
  const b = Number(value);
  if (value.trim() === '' || !Number.isFinite(b) || b <= 0)
    throw new CliError(`--baseline must be a distance in metres > 0, got '${value}'`, 2);
  return b;
}

function parseSampling(values: { frames?: string; fps?: string }): SamplingChoice {
  try {
    return parseSamplingChoice(values.frames, values.fps);
  } catch (e) {
    throw new CliError(`${errorMessage(e)} (--frames / --fps)`, 2);
  }
}

/** TUM timestamp of a frame: video time, a numeric file name (as in the TUM data sets), else its index. */
function timestampOf(input: FrameInput, i: number): number | string {
  const f = input.frames[i];
  if (input.kind === 'video') {
    const fps = input.video?.fps ?? Number.NaN;
    return fps > 0 ? f.sourceIndex / fps : f.sourceIndex;
  }
  return imageTimestamp(f.name, i);
}

const fmtMs = (ms: number): string =>
  ms >= 10_000 ? `${(ms / 1000).toFixed(0)} s` : ms >= 1000 ? `${(ms / 1000).toFixed(1)} s` : `${ms.toFixed(0)} ms`;

function progressLine(p: LocalizeProgress): string {
  const f = p.frame;
  const width = String(p.total).length;
  const what =
    f.role === 'keyframe-a'
      ? 'keyframe A (world)'
      : f.role === 'keyframe-b'
        ? 'keyframe B'
        : `${f.database.length} views${f.degenerate ? ', DEGENERATE' : ''}`;
  const eta = p.etaMs === null ? '' : `, ETA ${fmtMs(p.etaMs)}`;
  return `[${String(p.done).padStart(width)}/${p.total}] ${f.name}: ${what}, ${fmtMs(f.timingsMs.total)}${eta}`;
}

interface Exports {
  tum?: string;
  colmap?: string;
  posesJson?: string;
}

async function writeExports(
  exports: Exports,
  input: FrameInput,
  frames: FrameLocalization[],
  sizes: Map<number, [number, number]>,
): Promise<void> {
  if (exports.tum) {
    const header =
      'timestamp tx ty tz qx qy qz qw (camera-to-world, OpenCV axes, world = keyframe A) — reloc3r localize';
    await writeFile(
      exports.tum,
      writeTum(
        frames.map((f) => ({ timestamp: timestampOf(input, f.index), camToWorld: f.camToWorld })),
        { header },
      ),
    );
  }
  if (exports.posesJson) {
    const text = writePosesJson({
      frames: frames.map((f) => {
        const ts = timestampOf(input, f.index);
        return {
          name: f.name,
          timestamp: typeof ts === 'string' ? Number(ts) : ts,
          camToWorld: f.camToWorld,
          keyframe: f.role !== 'query',
          degenerate: f.degenerate,
          ...(f.conditioning === null ? {} : { conditioning: f.conditioning }),
        };
      }),
    });
    await writeFile(exports.posesJson, text);
  }
  if (exports.colmap) {
    const model = nominalPinholeModel(
      frames.map((f) => {
        const [width, height] = sizes.get(f.index) ?? [0, 0];
        return { name: f.name, width, height, camToWorld: f.camToWorld };
      }),
    );
    let text;
    try {
      text = writeColmapText(model);
    } catch (e) {
      throw new CliError(`--colmap: ${errorMessage(e)}`);
    }
    await mkdir(exports.colmap, { recursive: true });
    await writeFile(join(exports.colmap, 'cameras.txt'), text.camerasTxt);
    await writeFile(join(exports.colmap, 'images.txt'), text.imagesTxt);
    await writeFile(join(exports.colmap, 'points3D.txt'), text.points3DTxt);
  }
}

function humanReport(frames: FrameLocalization[], keyframes: [number, number], baselineText: string): string {
  const nameWidth = Math.max(4, ...frames.map((f) => f.name.length));
  const lines = [
    `camera poses (camToWorld, OpenCV axes; world = keyframe ${keyframes[0]}'s camera, keyframe ${keyframes[1]} at distance ${baselineText})`,
    `${'#'.padStart(4)}  ${'name'.padEnd(nameWidth)}  ${'centre x, y, z'.padEnd(30)}  rotation  note`,
  ];
  for (const f of frames) {
    const c = translationOf(f.camToWorld)
      .map((x) => x.toFixed(4).padStart(9))
      .join(' ');
    const note =
      f.role === 'keyframe-a'
        ? 'keyframe A'
        : f.role === 'keyframe-b'
          ? 'keyframe B'
          : f.degenerate
            ? 'DEGENERATE (rays near-parallel)'
            : '';
    lines.push(
      `${String(f.index).padStart(4)}  ${f.name.padEnd(nameWidth)}  ${c}  ${summarizePose(f.camToWorld).rotationDeg.toFixed(2).padStart(7)}°  ${note}`,
    );
  }
  const degenerate = frames.filter((f) => f.degenerate).length;
  if (degenerate > 0)
    lines.push(
      `${degenerate} frame(s) degenerate: their positions are unreliable (frames on the line through the keyframes)`,
    );
  return `${lines.join('\n')}\n`;
}

export const command: CliCommand = {
  name: 'localize',
  summary: 'camera pose of every video frame / image against two keyframes (streaming, keyframe token cache)',
  usage,
  async run(argv) {
    const parsed = parseCommandArgs('localize', argv, {
      allowPositionals: true,
      options: {
        ...MODEL_OPTION,
        ...RES_OPTION,
        keyframes: { type: 'string', default: 'first,last' },
        seq: { type: 'boolean', default: false },
        baseline: { type: 'string' },
        frames: { type: 'string' },
        fps: { type: 'string' },
        json: { type: 'boolean', default: false },
        tum: { type: 'string' },
        colmap: { type: 'string' },
        'poses-json': { type: 'string' },
        'frames-out': { type: 'string' },
        ...THREADS_OPTION,
        ...DTYPE_OPTION,
        ...RUNTIME_OPTION,
        quiet: { type: 'boolean', default: false },
      },
    });
    const { values, positionals } = parsed;
    if (positionals.length !== 1)
      throw new CliError('expected one FRAMES_DIR_OR_VIDEO: reloc3r localize FRAMES --model PATH', 2);
    const model = requireModel(values.model);
    const resolution = parseRes(values.res);
    const keyframeRefs = parseKeyframesOption(values.keyframes);
    const baseline = parseBaseline(values.baseline);
    const sampling = parseSampling(values);
    const numThreads = parseThreads(values.threads);
    const say = values.quiet ? () => undefined : log;
    const dtype = parseDtype(values.dtype);
    const runtime = parseRuntime(values.runtime);

    const tStart = performance.now();
    const input = await openFrameInput(positionals[0], { sampling, outDir: values['frames-out'] });
    const controller = new AbortController();
    const onSigint = (): void => controller.abort(new CliError('cancelled', 130));
    try {
      if (input.kind === 'images' && (values.frames !== undefined || values.fps !== undefined)) {
        throw new CliError(
          '--frames / --fps sample a video; a folder of images is used whole (every image, in name order)',
          2,
        );
      }
      if (input.frames.length < 2) {
        throw new CliError(
          `${positionals[0]} gives ${input.frames.length} frame(s): localization needs at least 2 (two keyframes)`,
        );
      }
      const keyframes = keyframesOf(values.keyframes, keyframeRefs, input.frames.length);
      const reloc3r = await loadModelForCommand(model, { runtime, dtype, threads: numThreads });
      const sizes = new Map<number, [number, number]>();
      const what =
        input.kind === 'video'
          ? `${input.frames.length} of ${input.sourceFrameCount} video frames`
          : `${input.frames.length} images`;
      say(
        `localizing ${what} against keyframes ${keyframes[0]} (${input.frames[keyframes[0]].name}) and ${keyframes[1]} (${input.frames[keyframes[1]].name}), ${values.seq ? 'seq' : 'pair'} mode, ${resolution}`,
      );
      process.once('SIGINT', onSigint);
      const results: FrameLocalization[] = [];
      const tRun = performance.now();
      try {
        const paths = input.frames.map((f) => f.path);
        for await (const frame of reloc3r.localize(paths, {
          keyframes,
          baseline,
          sequential: values.seq,
          resolution,
          signal: controller.signal,
          onProgress: (p) => say(progressLine({ ...p, frame: { ...p.frame, name: input.frames[p.frame.index].name } })),
        })) {
          sizes.set(frame.index, frame.imageSize);
          results.push({ ...frame, name: input.frames[frame.index].name });
        }
      } finally {
        await reloc3r.dispose();
      }
      const tEnd = performance.now();
      const frames = [...results].sort((a, b) => a.index - b.index);
      await writeExports(
        { tum: values.tum, colmap: values.colmap, posesJson: values['poses-json'] },
        input,
        frames,
        sizes,
      );
      const baselineText = baseline === undefined ? '1 (unit baseline, no metric scale)' : `${baseline} m`;
      const queries = frames.filter((f) => f.role === 'query');
      if (values.json) {
        writeJson({
          frames: frames.map((f) => ({
            index: f.index,
            name: f.name,
            sourceIndex: input.frames[f.index].sourceIndex,
            role: f.role,
            camToWorld: f.camToWorld,
            degenerate: f.degenerate,
            conditioning: f.conditioning,
            database: f.database,
          })),
          keyframes,
          mode: values.seq ? 'seq' : 'pair',
          baseline: baseline ?? 1,
          baselineUnit: baseline === undefined ? 'unit' : 'metres',
          degenerateFrames: frames.filter((f) => f.degenerate).length,
          input: {
            kind: input.kind,
            source: input.source,
            sourceFrameCount: input.sourceFrameCount,
            ...(input.video ? { fps: input.video.fps, codec: input.video.codec } : {}),
          },
          model: reloc3r.info.label,
          config: reloc3r.info.configFrom,
          resolution,
          dtype,
          backend: `${reloc3r.info.runtime}/${reloc3r.info.device}`,
          timingsMs: {
            sessionCreate: reloc3r.info.sessionMs,
            keyframes: frames.filter((f) => f.role !== 'query').reduce((s, f) => s + f.timingsMs.total, 0),
            queryMedian: queries.length > 0 ? median(queries.map((f) => f.timingsMs.total)) : null,
            localize: tEnd - tRun,
            total: tEnd - tStart,
          },
        });
      } else {
        process.stdout.write(humanReport(frames, keyframes, baselineText));
      }
      const perFrame = median(queries.map((f) => f.timingsMs.total));
      say(
        `done: ${frames.length} frames in ${fmtMs(tEnd - tRun)}${Number.isNaN(perFrame) ? '' : ` (${fmtMs(perFrame)} per query frame)`}`,
      );
      return 0;
    } finally {
      process.removeListener('SIGINT', onSigint);
      await input.cleanup();
    }
  },
};
