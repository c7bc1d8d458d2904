import { writeFile } from 'node:fs/promises';
import { localizationCsv, relposeCsv } from '../../src/eval/csv.ts';
import { EvalDataError, type EvalDataset } from '../../src/eval/dataset.ts';
import { evaluateLocalization, summarizeLocalization, checkKeyframes } from '../../src/eval/localize.ts';
import { relposePlotSvg } from '../../src/eval/plot-svg.ts';
import { oraclePoseSource, type PoseSource } from '../../src/eval/pose-source.ts';
import { evaluateRelativePoses, scoredErrors, summarizeRelativePoses, CLAMP_NOTE } from '../../src/eval/relpose.ts';
import { localizationReport, relposeReport, type ReportHeader } from '../../src/eval/report-text.ts';
import { CliError, log, parseCommandArgs, writeJson, type CliCommand } from '../cli-support.ts';
import {
  DTYPE_HELP,
  DTYPE_OPTION,
  helpRow,
  KEYFRAMES_HELP,
  MODEL_HELP,
  MODEL_OPTION,
  parseDtype,
  parseKeyframesOption,
  parsePositiveInt,
  parseRes,
  parseThreads,
  resolveKeyframeRefs,
  parseRuntime,
  RES_HELP,
  RES_OPTION,
  RUNTIME_HELP,
  RUNTIME_OPTION,
  THREADS_HELP,
  THREADS_OPTION,
} from '../cli-options.ts';
import { loadEvalData } from '../eval/load-dataset.ts';
import { countProgress } from '../progress.ts';
import { loadNetworkPoseSource, type PreprocessKind } from '../eval/network-source.ts';
import { evalVisloc } from '../eval/visloc-eval.ts';
import { VISLOC_OPTIONS } from './visloc.ts';
import { errorMessage } from '../../src/common/error-message.ts';

const usage = `reloc3r eval --data DIR (--model PATH_OR_URL | --oracle) [options]
       reloc3r eval --visloc --db DB --queries Q (--model M | --oracle) [--pairs FILE [--top K] | --retrieve K]
                    [--robust] [--res 224|512] [--runtime node|web] [--json]

Relative-pose evaluation as the reference's eval_relpose.py (AUC@5/10/20 of max(rotation, translation-direction)
error per pair, in percent), or localization against two keyframes with GT database poses.

Data (DIR):
  a folder with gt.json (the common format of ../shared/data: "pairs" with T_0to1 and K0/K1, or "views" with
  world->camera T_cw and K plus "suggested_pairs"), or the reference's ScanNet1500 layout (test.npz and
  scannet_test_1500/scene*/color|pose|intrinsic; images resized to 640x480 first, as the reference does).
  Only listed pairs are evaluated: image 0 = view 1, image 1 = view 2, and the view-2 head T_1from2 is scored
  against inv(T_0to1). A pair whose GT translation has zero length is skipped and reported.

Pose source (one of):
${helpRow('--model M', 17, MODEL_HELP)}
  --oracle         GT relative poses with a random translation scale (tests the protocol: AUC must be 100)

Options:
${helpRow('--res 224|512', 17, `${RES_HELP}; with --preprocess dataset: 512x384 or 224x224`)}
  --preprocess P   wild (default: the demo path, load_images) or dataset (the evaluation path: crop around the
                   principal point, cover-resize with Lanczos, centre crop to 512x384 or 224x224; needs K)
  --localize       localize the views strictly between the keyframes against them (needs a "views" gt.json)
${helpRow('--keyframes I,J', 17, `the two keyframes, with --localize: ${KEYFRAMES_HELP}`)}
  --max-pairs N    evaluate only the first N listed pairs
${helpRow('--threads N', 17, THREADS_HELP)}
${helpRow('--dtype D', 17, DTYPE_HELP)}
${helpRow('--runtime R', 17, RUNTIME_HELP)}
  --seed N         the oracle's random seed (default 777)
  --csv PATH       per-pair (or per-frame) errors as CSV
  --plot PATH.svg  error curves (fraction of pairs vs threshold: rotation, translation, max; AUC marked)
  --json           print only one JSON object on stdout:
                   {"auc": {"5", "10", "20"}, "pairs", "skipped", ...} or, with --localize,
                   {"median": {"t_m", "r_deg"}, "frames", ...}; logs go to stderr

Visual localization (--visloc): every posed query (DB itself: the 7 Scenes / Cambridge test split, or each
database image against the others) is localized as by reloc3r visloc (see its --help for DB, Q and retrieval);
reports the median centre error (m) and rotation error (deg) of the scene and the share of queries within
(0.05 m, 5 deg), (0.25 m, 2 deg), (0.5 m, 5 deg), (5 m, 10 deg). --oracle must give 0 error. Also the GT
rotation and centre distance between each query and the images it used (median and mean).
  --reference-pairs FILE   also the recall of the images used against FILE's first K per query (K = the
                           number used), e.g. a list from reloc3r pairs --from-poses

Note: ${CLAMP_NOTE}.`;

function parsePreprocess(v: string): PreprocessKind {
  if (v === 'wild' || v === 'dataset') return v;
  throw new CliError(`--preprocess must be wild or dataset, got '${v}'`, 2);
}

async function writeOut(path: string, text: string, what: string): Promise<void> {
  try {
    await writeFile(path, text);
  } catch (e) {
    throw new CliError(`cannot write the ${what} to ${path} (${(e as NodeJS.ErrnoException).code ?? String(e)})`);
  }
  log(`${what} written to ${path}`);
}

const fmtErr = (x: number | undefined): string => (x === undefined ? '' : Number.isNaN(x) ? 'NaN' : `${x.toFixed(2)}°`);

export const command: CliCommand = {
  name: 'eval',
  summary: 'evaluate relative pose (AUC@5/10/20) or keyframe localization on a posed data set',
  usage,
  async run(argv) {
    const parsed = parseCommandArgs('eval', argv, {
      allowPositionals: false,
      strict: true,
      options: {
        ...VISLOC_OPTIONS,
        visloc: { type: 'boolean', default: false },
        'reference-pairs': { type: 'string' },
        data: { type: 'string' },
        ...MODEL_OPTION,
        ...RES_OPTION,
        preprocess: { type: 'string', default: 'wild' },
        localize: { type: 'boolean', default: false },
        keyframes: { type: 'string' },
        'max-pairs': { type: 'string' },
        ...THREADS_OPTION,
        ...DTYPE_OPTION,
        ...RUNTIME_OPTION,
        seed: { type: 'string' },
        csv: { type: 'string' },
        plot: { type: 'string' },
        json: { type: 'boolean', default: false },
      },
    });
    const v = parsed.values;
    if (v.visloc) {
      if (v.data !== undefined) throw new CliError('--visloc takes --db and --queries, not --data', 2);
      return evalVisloc(v, v.json, v['reference-pairs']);
    }
    for (const flag of [
      'db',
      'queries',
      'pairs',
      'top',
      'retrieve',
      'robust',
      'tum-trajectory',
      'tum-images',
      'reference-pairs',
    ] as const) {
      if (v[flag] !== undefined && v[flag] !== false) throw new CliError(`--${flag} applies to --visloc only`, 2);
    }
    if (!v.data) throw new CliError('--data DIR is required (see reloc3r eval --help)', 2);
    if (v.oracle === (v.model !== undefined))
      throw new CliError('give exactly one pose source: --model PATH_OR_URL or --oracle', 2);
    const res = parseRes(v.res ?? '512');
    const preprocess = parsePreprocess(v.preprocess);
    const maxPairs = parsePositiveInt(v['max-pairs'], '--max-pairs');
    const numThreads = parseThreads(v.threads);
    const dtype = parseDtype(v.dtype);
    if (v.oracle && dtype !== 'fp32') throw new CliError('--dtype applies to --model, not --oracle', 2);
    const runtime = parseRuntime(v.runtime);
    if (v.oracle && runtime !== 'node') throw new CliError('--runtime applies to --model, not --oracle', 2);
    const seed = v.seed === undefined ? 777 : Number(v.seed);
    if (!Number.isInteger(seed) || seed < 0)
      throw new CliError(`--seed must be a non-negative integer, got '${v.seed}'`, 2);
    if (v.keyframes !== undefined && !v.localize) throw new CliError('--keyframes only applies with --localize', 2);
    if (v.localize && v.keyframes === undefined)
      throw new CliError('--localize needs --keyframes I,J (0-based view indices)', 2);
    if (v.localize && v.plot)
      throw new CliError('--plot draws relative-pose error curves; it is not available with --localize', 2);
    if (v.plot !== undefined && !v.plot.toLowerCase().endsWith('.svg'))
      throw new CliError(`--plot writes SVG: give a path ending in .svg, got '${v.plot}'`, 2);
    const keyframeRefs = v.keyframes === undefined ? undefined : parseKeyframesOption(v.keyframes);

    let ds: EvalDataset;
    try {
      ds = await loadEvalData(v.data);
    } catch (e) {
      if (e instanceof EvalDataError) throw new CliError(e.message);
      throw e;
    }
    let keyframes: [number, number] | undefined;
    if (keyframeRefs) {
      if (!ds.views)
        throw new CliError(
          `--localize needs posed views (a gt.json with "views"); ${ds.name} (${ds.format}) has pairs only`,
        );
      try {
        keyframes = checkKeyframes(resolveKeyframeRefs(keyframeRefs, ds.views.length), ds.views.length);
      } catch (e) {
        if (e instanceof EvalDataError) throw new CliError(`--keyframes: ${e.message}`, 2);
        throw e;
      }
    }

    const t0 = performance.now();
    const source: PoseSource = v.oracle
      ? oraclePoseSource(seed)
      : await loadNetworkPoseSource(v.model as string, { res, preprocess, numThreads, dtype, runtime });
    const settings =
      source.kind === 'oracle' ? `oracle seed ${seed} (no images are read)` : `res ${res}, preprocess ${preprocess}`;
    const header: ReportHeader = { set: ds.name, format: ds.format, source: source.name, settings };
    const common = { set: ds.name, format: ds.format, source: source.name, kind: source.kind, res, preprocess };
    try {
      if (keyframes && ds.views) {
        log(
          `${ds.name}: localizing views ${keyframes[0] + 1}..${keyframes[1] - 1} against keyframes ${keyframes.join(' and ')} with ${source.name}`,
        );
        const tick = countProgress('frame');
        const frames = await evaluateLocalization(ds.views, keyframes, source, {
          onFrame: (f, done, total) =>
            tick(done, total, `view ${f.view}: ${f.tErrM.toFixed(4)} m, ${fmtErr(f.rErrDeg)}`),
        });
        const summary = summarizeLocalization(frames, keyframes);
        if (v.csv) await writeOut(v.csv, localizationCsv(frames), 'per-frame CSV');
        if (v.json) {
          writeJson({
            ...common,
            ...summary,
            perFrame: frames.map((f) => ({
              view: f.view,
              t_m: f.tErrM,
              r_deg: f.rErrDeg,
              degenerate: f.degenerate,
              conditioning: f.conditioning,
            })),
            seconds: (performance.now() - t0) / 1000,
          });
        } else process.stdout.write(localizationReport(header, frames, summary));
        return 0;
      }

      const pairs = maxPairs === undefined ? ds.pairs : ds.pairs.slice(0, maxPairs);
      log(
        `${ds.name}: ${pairs.length} of ${ds.pairs.length} listed pairs with ${source.name}${source.kind === 'network' ? `, ${settings}` : ''}`,
      );
      const tick = countProgress('pair');
      const results = await evaluateRelativePoses(pairs, source, {
        onPair: (r, done, total) =>
          tick(done, total, `${r.pair.label}: ${r.status === 'ok' ? `max ${fmtErr(r.errors?.maxErrDeg)}` : 'skipped'}`),
      });
      for (const r of results)
        if (r.status === 'skipped') log(`skipped pair ${r.pair.index} (${r.pair.label}): ${r.reason}`);
      let summary;
      try {
        summary = summarizeRelativePoses(results);
      } catch (e) {
        throw new CliError(errorMessage(e));
      }
      if (v.csv) await writeOut(v.csv, relposeCsv(results), 'per-pair CSV');
      if (v.plot) {
        const subtitle = `${source.kind === 'oracle' ? 'oracle' : source.name}; ${settings}`;
        await writeOut(
          v.plot,
          relposePlotSvg(scoredErrors(results), summary, `${ds.name}: relative pose error curves`, subtitle),
          'error-curve plot',
        );
      }
      if (v.json) {
        writeJson({
          ...common,
          ...summary,
          listed: ds.pairs.length,
          maxPairs: maxPairs ?? null,
          seconds: (performance.now() - t0) / 1000,
        });
      } else process.stdout.write(relposeReport(header, results, summary));
      return 0;
    } finally {
      await source.dispose?.();
    }
  },
};
