import { readdirSync, readFileSync, statSync } from 'node:fs';
import { basename, join } from 'node:path';
import {
  intrinsicsFromFov,
  intrinsicsFromValues,
  parseIntrinsicsText,
  type Intrinsics,
} from '../../src/geometry/intrinsics.ts';
import { pairGroundTruthFromFiles, type TextFile } from '../../src/geometry/formats/pair-poses.ts';
import { decodeImageBytes } from '../../src/image/decode-node.ts';
import { intrinsicsFromExif, readExifCameraTags } from '../../src/image/exif-camera.ts';
import { preprocessImage } from '../../src/image/preprocess.ts';
import { loadModelNode } from '../../src/model/load-model-node.ts';
import { explainPair, type ExplainReport } from '../../src/pipeline/explain.ts';
import { estimateRelativePose } from '../../src/pipeline/relative-pose.ts';
import { resolveCheckpointNode } from '../../src/weights/checkpoint-source-node.ts';
import { CliError, log, parseCommandArgs, writeJson, type CliCommand } from '../cli-support.ts';
import { helpRow, MODEL_HELP, MODEL_OPTION, parseRes, requireModel, RES_HELP, RES_OPTION } from '../cli-options.ts';
import { parseProbeBlocks, writeCrossAttentionFiles } from '../explain/cross-attention-files.ts';
import { progressPrinter } from '../progress.ts';
import { errorMessage } from '../../src/common/error-message.ts';

const usage = `reloc3r explain IMG1 IMG2 --model PATH_OR_URL [--res 224|512] [--intrinsics fx,fy,cx,cy | --fov DEG]
                [--gt POSES] [--attention DIR [--blocks all|K,...]] [--json]

Everything the app's Explain view shows for a pair, from one network run: the 9D -> rotation steps of both
heads, the intrinsics, the fundamental matrix and epipoles, and with --gt the errors against a known pose.

${helpRow('--model', 14, MODEL_HELP)}
${helpRow('--res', 14, RES_HELP)}
  --intrinsics  fx,fy,cx,cy for both photos, in ORIGINAL photo pixels (pixel centres at integers: the centre
                of a W x H photo is ((W-1)/2, (H-1)/2)). Default: each photo's EXIF (FocalLengthIn35mmFilm,
                or FocalLength with the focal-plane resolution), else --fov
  --fov         assumed horizontal field of view in degrees when EXIF has no focal length (default 60)
  --gt          known poses of the two photos: a reloc3r poses JSON, a TUM trajectory, a COLMAP folder (or its
                images.txt with cameras.txt beside it), or a file holding a 4x4 T_1from2; frames are matched
                to the photos by file name or time stamp
  --attention   also write the decoder cross-attention probabilities (after softmax) into DIR:
                cross_attn_q1.npy [blocks, heads, N1, N2] (view-1 patches attending to view-2 patches) and
                cross_attn_q2.npy [blocks, heads, N2, N1], float32, row-major patch order, plus cross_attn.json
  --blocks      decoder blocks for --attention: 'all' or 0-based indices K,... (default: the middle block,
                dec_blocks[5] of 12 as in the paper's figures)
  --json        print exactly one JSON object on stdout:
                {view1, view2: {rot9 (raw, row-major), rowNormalized, svd {U, S, V} (of the transposed
                 row-normalised matrix), det (det(V Uᵀ) before the fix), R, t},
                 intrinsics1, intrinsics2 {K, width, height, source, sourceDetail},
                 F_2from1 (x2ᵀ F x1 = 0, original pixels, unit norm, from the view-2 head's T_1from2),
                 epipole1, epipole2 {pixel, homogeneous, inFront},
                 gt {F_2from1, rotationErrorDeg, translationErrorDeg} with --gt,
                 attention {dir, files, blocks, heads, shapeQ1, shapeQ2} with --attention}`;

function readGtFiles(path: string): TextFile[] {
  let st;
  try {
    st = statSync(path);
  } catch {
    throw new CliError(`--gt: no such file or folder '${path}'`, 2);
  }
  const dir = st.isDirectory() ? path : null;
  const files = dir
    ? readdirSync(dir).filter((f) => f === 'images.txt' || f === 'cameras.txt')
    : basename(path) === 'images.txt'
      ? ['images.txt', 'cameras.txt']
      : [basename(path)];
  const base = dir ?? join(path, '..');
  if (files.length === 0) throw new CliError(`--gt: '${path}' is a folder without COLMAP images.txt / cameras.txt`, 2);
  return files.map((f) => {
    try {
      return { name: f, text: readFileSync(join(base, f), 'utf8') };
    } catch {
      throw new CliError(`--gt: cannot read '${join(base, f)}'`, 2);
    }
  });
}

const fmt = (m: number[][]): string => m.map((r) => `[${r.map((x) => x.toPrecision(6)).join(', ')}]`).join(' ');

function printText(r: ExplainReport): void {
  const lines = [
    'camera 2 relative to camera 1 (OpenCV axes); epipolar geometry from the view-2 head T_1from2',
    ...(['view1', 'view2'] as const).map(
      (v) =>
        `  ${v} head: singular values ${r[v].svd.S.map((s) => s.toFixed(4)).join(', ')}, det(V Uᵀ) ${r[v].det.toFixed(3)}, R ${fmt(r[v].R)}`,
    ),
    `  K1 ${fmt(r.intrinsics1.K)} (${r.intrinsics1.sourceDetail})`,
    `  K2 ${fmt(r.intrinsics2.K)} (${r.intrinsics2.sourceDetail})`,
    `  F_2from1 ${r.F_2from1 ? fmt(r.F_2from1) : 'undefined (no baseline)'}`,
    `  epipole1 ${JSON.stringify(r.epipole1?.pixel ?? null)}, epipole2 ${JSON.stringify(r.epipole2?.pixel ?? null)} (pixels)`,
  ];
  if (r.gt)
    lines.push(
      `  vs GT     rotation ${r.gt.rotationErrorDeg.toFixed(3)} deg, translation direction ${r.gt.translationErrorDeg.toFixed(3)} deg`,
    );
  process.stdout.write(`${lines.join('\n')}\n`);
}

export const command: CliCommand = {
  name: 'explain',
  summary: '9D -> rotation steps, intrinsics, fundamental matrix, epipoles, errors vs a known pose',
  usage,
  async run(argv) {
    const { values, positionals } = parseCommandArgs('explain', argv, {
      allowPositionals: true,
      options: {
        ...MODEL_OPTION,
        ...RES_OPTION,
        intrinsics: { type: 'string' },
        fov: { type: 'string' },
        gt: { type: 'string' },
        attention: { type: 'string' },
        blocks: { type: 'string' },
        json: { type: 'boolean', default: false },
      },
    });
    if (positionals.length !== 2) throw new CliError('expected two images: reloc3r explain IMG1 IMG2 --model PATH', 2);
    const model = requireModel(values.model);
    if (values.intrinsics !== undefined && values.fov !== undefined)
      throw new CliError('give --intrinsics or --fov, not both', 2);
    const resolution = parseRes(values.res);
    let typed: ReturnType<typeof parseIntrinsicsText> | undefined;
    try {
      typed = values.intrinsics === undefined ? undefined : parseIntrinsicsText(values.intrinsics);
    } catch (e) {
      throw new CliError(`--intrinsics: ${errorMessage(e)}`, 2);
    }
    const fov = values.fov === undefined ? undefined : Number(values.fov);
    if (fov !== undefined && !(fov > 0 && fov < 180))
      throw new CliError(`--fov must be a number of degrees between 0 and 180, got '${values.fov}'`, 2);
    const gtFiles = values.gt === undefined ? undefined : readGtFiles(values.gt);
    if (values.blocks !== undefined && values.attention === undefined)
      throw new CliError('--blocks needs --attention DIR (where to write the attention maps)', 2);

    const bytes = positionals.map((p) => {
      try {
        return new Uint8Array(readFileSync(p));
      } catch {
        throw new CliError(`cannot read image '${p}'`, 2);
      }
    });
    const images = await Promise.all(bytes.map((b, i) => decodeImageBytes(b, basename(positionals[i]))));
    const intrinsics: Intrinsics[] = await Promise.all(
      images.map(async (img, i) => {
        if (typed) return intrinsicsFromValues(img.width, img.height, typed, 'typed', '--intrinsics');
        if (fov !== undefined) return intrinsicsFromFov(img.width, img.height, fov);
        return intrinsicsFromExif(await readExifCameraTags(bytes[i]), img.width, img.height);
      }),
    );
    const gt = gtFiles ? pairGroundTruthFromFiles(gtFiles, [positionals[0], positionals[1]]) : undefined;
    if (gt) log(`ground truth: ${gt.sourceDetail}`);

    const resolved = await resolveCheckpointNode(model, { onProgress: progressPrinter() });
    if (resolved.notice) log(resolved.notice);
    const loaded = await loadModelNode(resolved, {});
    try {
      const result = await estimateRelativePose(
        loaded.model,
        preprocessImage(images[0], resolution),
        preprocessImage(images[1], resolution),
      );
      const report = explainPair({
        view1: result.raw.view1,
        view2: result.raw.view2,
        intrinsics1: intrinsics[0],
        intrinsics2: intrinsics[1],
        gtT_1from2: gt?.T_1from2,
      });
      const attention =
        values.attention === undefined
          ? undefined
          : await writeCrossAttentionFiles(
              values.attention,
              await loaded.model.crossAttention(
                ...result.encoded,
                parseProbeBlocks(values.blocks, loaded.model.config),
              ),
            );
      if (attention) log(`cross-attention of blocks ${attention.blocks.join(', ')} written to ${attention.dir}`);
      if (values.json) writeJson(attention ? { ...report, attention } : report);
      else printText(report);
      return 0;
    } finally {
      await loaded.model.dispose();
    }
  },
};
