/**
 * `reloc3r eval` as a user runs it: the oracle on every shared data set with a gt.json (AUC must be 100), TUM
 * keyframe localization (median errors 0), the ScanNet1500 layout (tiny fixture), outputs, and error paths.
 */
import { spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, readdirSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import { RELPOSE_CSV_HEADER } from '../../../src/eval/csv.ts';
import { dataDir, repoRoot, smallModelDir } from '../../support/paths.ts';
import { expectOneLineError, runCli, type CliResult } from '../../support/run-cli.ts';

/** In-process (the dispatcher's own main); the two process-level checks below spawn bin/reloc3r.mjs. */
const evalCli = (...args: string[]): Promise<CliResult> => runCli('eval', ...args);

function spawnEval(...args: string[]) {
  return spawnSync(process.execPath, ['bin/reloc3r.mjs', 'eval', ...args], { encoding: 'utf8', cwd: repoRoot });
}

function jsonOf(r: CliResult): Record<string, unknown> {
  expect(r.status, r.stderr).toBe(0);
  const lines = r.stdout.trim().split('\n');
  expect(lines).toHaveLength(1);
  return JSON.parse(lines[0]) as Record<string, unknown>;
}

const setsWithGt = readdirSync(dataDir)
  .filter((d) => existsSync(join(dataDir, d, 'gt.json')))
  .sort();
const tum = join(dataDir, 'tum_fr3_long_office');
const scannetFixture = join(repoRoot, 'tests', 'fixtures', 'scannet1500');

/** Listed pair counts, read from each gt.json here (not from the code under test). */
function listedPairs(set: string): number {
  const doc = JSON.parse(readFileSync(join(dataDir, set, 'gt.json'), 'utf8')) as {
    pairs?: unknown[];
    suggested_pairs?: unknown[];
  };
  return (doc.pairs ?? doc.suggested_pairs ?? []).length;
}

describe('reloc3r eval --oracle', () => {
  it('finds the shared sets', () => {
    expect(setsWithGt).toEqual([
      'middlebury_temple_sparse_ring',
      'scannet_sample',
      'strecha_fountain_p11',
      'tum_fr3_long_office',
    ]);
  });

  it.each(setsWithGt)('%s: AUC@5/10/20 = 100 (1e-3) over every listed pair', async (set) => {
    const out = jsonOf(await evalCli('--data', join(dataDir, set), '--oracle', '--json'));
    const auc = out.auc as Record<string, number>;
    expect(Object.keys(auc)).toEqual(['5', '10', '20']);
    for (const k of ['5', '10', '20']) expect(Math.abs(auc[k] - 100)).toBeLessThanOrEqual(1e-3);
    expect(out.pairs).toBe(listedPairs(set));
    expect(out.skipped).toBe(0);
    expect(out.kind).toBe('oracle');
    expect(String(out.note)).toMatch(/clamped/);
  });

  it.each([
    ['0,4', [1, 2, 3]],
    ['4,8', [5, 6, 7]],
  ])('TUM localization against keyframes %s: median errors 0 (1e-6)', async (kf, queries) => {
    const out = jsonOf(await evalCli('--data', tum, '--oracle', '--localize', '--keyframes', kf, '--json'));
    const median = out.median as { t_m: number; r_deg: number };
    expect(Math.abs(median.t_m)).toBeLessThanOrEqual(1e-6);
    expect(Math.abs(median.r_deg)).toBeLessThanOrEqual(1e-6);
    expect(out.frames).toBe(3);
    expect((out.perFrame as { view: number }[]).map((f) => f.view)).toEqual(queries);
    expect(out.degenerate).toBe(0);
  });

  it('TUM localization: --keyframes first,last is the same run as 0,32 (33 views, counted in gt.json)', async () => {
    const doc = JSON.parse(readFileSync(join(tum, 'gt.json'), 'utf8')) as { views: unknown[] };
    const last = doc.views.length - 1;
    const byName = jsonOf(
      await evalCli('--data', tum, '--oracle', '--localize', '--keyframes', 'first,last', '--json'),
    );
    const byIndex = jsonOf(
      await evalCli('--data', tum, '--oracle', '--localize', '--keyframes', `0,${last}`, '--json'),
    );
    expect(byName.keyframes).toEqual([0, last]);
    expect({ ...byName, seconds: 0 }).toEqual({ ...byIndex, seconds: 0 });
  });

  it('ScanNet1500 layout (fixture): pairs from test.npz, the zero-baseline pair skipped and reported', async () => {
    const r = await evalCli('--data', scannetFixture, '--oracle', '--json');
    const out = jsonOf(r);
    expect(out).toMatchObject({ format: 'ScanNet1500', pairs: 2, skipped: 1, listed: 3 });
    expect(out.skippedPairs).toEqual([
      { index: 2, label: 'scene0708_01 0 30', reason: expect.stringMatching(/zero-length GT translation/) },
    ]);
    expect((out.auc as Record<string, number>)['5']).toBeGreaterThan(100 - 1e-3);
    expect(r.stderr).toMatch(/skipped pair 2 \(scene0708_01 0 30\)/);
  });

  it('--runtime web (onnxruntime-web WASM) scores the same per-pair errors as onnxruntime-node (1e-3 deg)', async () => {
    const dir = mkdtempSync(join(tmpdir(), 'r3-eval-'));
    const errors = async (runtime: string) => {
      const csv = join(dir, `${runtime}.csv`);
      const args = ['--data', join(dataDir, 'middlebury_temple_sparse_ring'), '--model', smallModelDir, '--res', '224'];
      const out = jsonOf(await evalCli(...args, '--max-pairs', '3', '--runtime', runtime, '--csv', csv, '--json'));
      const [header, ...rows] = readFileSync(csv, 'utf8').trim().split('\n');
      const col = header.split(',').indexOf('rot_err_deg');
      return { source: String(out.source), rot: rows.map((r) => Number(r.split(',')[col])) };
    };
    const node = await errors('node');
    const web = await errors('web');
    expect(node.source).toMatch(/onnxruntime-node\/cpu/);
    expect(web.source).toMatch(/onnxruntime-web\/wasm/);
    expect(web.rot).toHaveLength(3);
    web.rot.forEach((e, i) =>
      expect(Math.abs(e - node.rot[i]), JSON.stringify([node.rot, web.rot])).toBeLessThan(1e-3),
    );
  });

  it('writes the CSV and the SVG plot, and a readable table without --json', async () => {
    const dir = mkdtempSync(join(tmpdir(), 'r3-eval-'));
    const csv = join(dir, 'pairs.csv');
    const svg = join(dir, 'curves.svg');
    const r = await evalCli(
      '--data',
      join(dataDir, 'middlebury_temple_sparse_ring'),
      '--oracle',
      '--csv',
      csv,
      '--plot',
      svg,
      '--max-pairs',
      '5',
    );
    expect(r.status, r.stderr).toBe(0);
    expect(r.stdout).toMatch(/AUC@5\s+AUC@10\s+AUC@20/);
    expect(r.stdout).toMatch(/100\.00\s+100\.00\s+100\.00/);
    expect(r.stdout).toMatch(/pairs scored 5, skipped 0/);
    expect(r.stdout).toMatch(/cosines clamped/);
    const rows = readFileSync(csv, 'utf8').trim().split('\n');
    expect(rows[0]).toBe(RELPOSE_CSV_HEADER.join(','));
    expect(rows).toHaveLength(6);
    expect(rows[1]).toMatch(/^0,0-1,0,1,.*templeSR0001\.png,.*templeSR0002\.png,ok,/);
    const text = readFileSync(svg, 'utf8');
    expect(text).toMatch(/^<svg/);
    expect(text).toContain('error threshold (degrees)');
    expect(text).toContain('@20°: 100.0%');
  });

  it('localization as a table, and a per-frame CSV', async () => {
    const dir = mkdtempSync(join(tmpdir(), 'r3-eval-'));
    const csv = join(dir, 'frames.csv');
    const r = await evalCli('--data', tum, '--oracle', '--localize', '--keyframes', '0,4', '--csv', csv);
    expect(r.status, r.stderr).toBe(0);
    expect(r.stdout).toMatch(/localization of views 1\.\.3 against keyframes 0 and 4/);
    expect(r.stdout).toMatch(/median: translation 0\.000000 m, rotation 0\.0000° over 3 frames/);
    expect(
      readFileSync(csv, 'utf8')
        .trim()
        .split('\n')
        .map((l) => l.split(',')[0]),
    ).toEqual(['view', '1', '2', '3']);
  });
});

describe('reloc3r eval error paths: one clear stderr line, non-zero exit', () => {
  const empty = mkdtempSync(join(tmpdir(), 'r3-eval-empty-'));
  const badJson = mkdtempSync(join(tmpdir(), 'r3-eval-bad-'));
  writeFileSync(join(badJson, 'gt.json'), '{"views": [');
  const missingImg = mkdtempSync(join(tmpdir(), 'r3-eval-missing-'));
  mkdirSync(join(missingImg, 'images'));
  writeFileSync(
    join(missingImg, 'gt.json'),
    JSON.stringify({
      pairs: [
        {
          image0: 'images/a.jpg',
          image1: 'images/b.jpg',
          T_0to1: [
            [1, 0, 0, 1],
            [0, 1, 0, 0],
            [0, 0, 1, 0],
            [0, 0, 0, 1],
          ],
        },
      ],
    }),
  );
  it.each([
    ['missing dir', ['--data', join(empty, 'nope'), '--oracle'], /no such data directory: .*nope/],
    ['no gt.json', ['--data', empty, '--oracle'], /has no gt\.json \(nor a ScanNet1500 test\.npz\)/],
    ['video set (no gt.json)', ['--data', join(dataDir, 'video_cotracker_apple'), '--oracle'], /has no gt\.json/],
    ['invalid gt.json', ['--data', badJson, '--oracle'], /gt\.json is not valid JSON/],
    ['missing image', ['--data', missingImg, '--oracle'], /image not found: .*a\.jpg \(and 1 more of 2\)/],
    [
      'keyframes out of range',
      ['--data', tum, '--oracle', '--localize', '--keyframes', '0,40'],
      /keyframes 0,40 out of range: the data set has views 0\.\.32/,
    ],
    [
      'keyframes without a view between',
      ['--data', tum, '--oracle', '--localize', '--keyframes', '4,5'],
      /at least one view strictly between/,
    ],
    [
      'keyframes reversed',
      ['--data', tum, '--oracle', '--localize', '--keyframes', '8,4'],
      /at least one view strictly between/,
    ],
    [
      'keyframes not numbers',
      ['--data', tum, '--oracle', '--localize', '--keyframes', 'a,b'],
      /--keyframes: 'a' is not a 0-based index, 'first' or 'last'/,
    ],
    ['--localize without keyframes', ['--data', tum, '--oracle', '--localize'], /--localize needs --keyframes/],
    [
      'localization on a pairs-only set',
      ['--data', join(dataDir, 'scannet_sample'), '--oracle', '--localize', '--keyframes', '0,2'],
      /needs posed views/,
    ],
    ['no pose source', ['--data', tum], /exactly one pose source/],
    ['both pose sources', ['--data', tum, '--oracle', '--model', 'x'], /exactly one pose source/],
    ['bad --res', ['--data', tum, '--oracle', '--res', '300'], /--res must be 224 or 512/],
    ['bad --preprocess', ['--data', tum, '--oracle', '--preprocess', 'crop'], /--preprocess must be wild or dataset/],
    [
      'missing checkpoint',
      ['--data', tum, '--model', join(empty, 'none.safetensors')],
      /no such checkpoint file or folder/,
    ],
    ['unknown option', ['--data', tum, '--oracle', '--frobnicate'], /Unknown option/],
    [
      'bad --runtime',
      ['--data', tum, '--model', 'x', '--runtime', 'cuda'],
      /--runtime must be node or web, got 'cuda'/,
    ],
    ['--runtime with the oracle', ['--data', tum, '--oracle', '--runtime', 'web'], /--runtime applies to --model/],
    [
      '--reference-pairs without --visloc',
      ['--data', tum, '--oracle', '--reference-pairs', 'p.txt'],
      /--reference-pairs applies to --visloc only/,
    ],
  ])('%s', async (_name, args, message) => {
    const r = await evalCli(...args);
    expectOneLineError(r, /^reloc3r eval: /);
    expect(r.stderr).toMatch(message);
  });
});

describe('reloc3r eval as a process (bin/reloc3r.mjs)', () => {
  it('--json: exactly one JSON object on stdout, exit 0', () => {
    const r = spawnEval('--data', join(dataDir, 'middlebury_temple_sparse_ring'), '--oracle', '--json');
    expect(r.status, r.stderr).toBe(0);
    const lines = r.stdout.trim().split('\n');
    expect(lines).toHaveLength(1);
    expect(JSON.parse(lines[0])).toMatchObject({ pairs: 13, skipped: 0 });
  });

  it('an error: one stderr line, exit code 1', () => {
    const r = spawnEval('--data', join(dataDir, 'nope'), '--oracle');
    expect(r.status).toBe(1);
    expect(r.stdout).toBe('');
    expect(r.stderr.trim().split('\n')).toEqual([expect.stringMatching(/^reloc3r eval: no such data directory/)]);
  });
});
