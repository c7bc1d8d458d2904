import { copyFileSync, mkdirSync, mkdtempSync, readFileSync, readdirSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import { readColmapText } from '../../../src/geometry/formats/colmap.ts';
import { readPosesJson, writePosesJson } from '../../../src/geometry/formats/poses-json.ts';
import { readTum } from '../../../src/geometry/formats/tum.ts';
import { maxAbsDiff, type Mat4Rows } from '../../../src/geometry/mat4.ts';
import { averageMotion } from '../../../src/geometry/motion-averaging.ts';
import { dataDir, smallModelDir } from '../../support/paths.ts';
import { camToWorldOf, loadGt } from '../../support/real-gt.ts';
import { runCli } from '../../support/run-cli.ts';

const strecha = join(dataDir, 'strecha_fountain_p11');
const tum = join(dataDir, 'tum_fr3_long_office');

interface JsonQuery {
  name: string;
  camToWorld: Mat4Rows;
  database: string[];
  degenerate: boolean;
  conditioning: number;
  error?: { t_m: number; r_deg: number };
  retrievedGt?: { rotDeg: number; distM: number }[];
  T_dbFromQuery: Mat4Rows[];
}

describe('reloc3r visloc', () => {
  it('--oracle with a pairs file: every query used exactly its listed top K (--top 2 cuts) and equals its GT', async () => {
    const tmp = mkdtempSync(join(tmpdir(), 'r3-visloc-'));
    const pairs = join(tmp, 'pairs.txt');
    writeFileSync(
      pairs,
      [
        'images/0000.jpg images/0005.jpg',
        'images/0000.jpg images/0002.jpg',
        'images/0000.jpg images/0009.jpg',
        '0003.jpg 0010.jpg',
        '0003.jpg 0001.jpg 0.93',
        '# comment',
        'images/0007.jpg images/0006.jpg',
        'images/0007.jpg images/0008.jpg',
      ].join('\n'),
    );
    const gt = loadGt('strecha_fountain_p11');
    // With the database folder itself as the queries, all 11 run, and the list does not cover them: refused.
    const all = await runCli('visloc', '--db', strecha, '--queries', strecha, '--oracle', '--pairs', pairs, '--json');
    expect(all.status).toBe(2);
    expect(all.stderr).toMatch(/the pairs file lists no database image for query images\/0001\.jpg/);
    // A query folder holding just three of the images (copied, with a gt.json of those three).
    const qdir = join(tmp, 'queries');
    mkdirSync(join(qdir, 'images'), { recursive: true });
    const keep = [0, 3, 7];
    for (const i of keep) copyFileSync(join(strecha, gt.views[i].image), join(qdir, gt.views[i].image));
    writeFileSync(
      join(qdir, 'gt.json'),
      JSON.stringify({ ...gt, views: keep.map((i) => gt.views[i]), suggested_pairs: [[0, 1]] }),
    );
    const expected = {
      'images/0000.jpg': ['images/0005.jpg', 'images/0002.jpg', 'images/0009.jpg'],
      'images/0003.jpg': ['images/0010.jpg', 'images/0001.jpg'],
      'images/0007.jpg': ['images/0006.jpg', 'images/0008.jpg'],
    };
    for (const top of [undefined, 2]) {
      const r = await runCli(
        'visloc',
        '--db',
        strecha,
        '--queries',
        qdir,
        '--oracle',
        '--pairs',
        pairs,
        '--json',
        ...(top ? ['--top', String(top)] : []),
      );
      expect(r.status, r.stderr).toBe(0);
      const out = JSON.parse(r.stdout) as { queries: JsonQuery[] };
      expect(out.queries.map((q) => q.name)).toEqual(Object.keys(expected));
      for (const q of out.queries) {
        const listed = expected[q.name as keyof typeof expected];
        expect(q.database).toEqual(top ? listed.slice(0, top) : listed);
        const view = gt.views.find((v) => v.image === q.name);
        expect(maxAbsDiff(q.camToWorld, camToWorldOf(view as never))).toBeLessThan(1e-9);
        expect(q.error?.t_m).toBeLessThan(1e-9);
        expect(q.retrievedGt).toHaveLength(q.database.length);
        // The raw heads are in the output: averaging them over the listed images gives the pose again.
        const dbPose = (name: string) => camToWorldOf(gt.views.find((v) => v.image === name) as never);
        expect(q.T_dbFromQuery).toHaveLength(q.database.length);
        const again = averageMotion(q.database.map(dbPose), q.T_dbFromQuery).camToWorld;
        expect(maxAbsDiff(again, q.camToWorld)).toBeLessThan(1e-12);
      }
    }
  });

  it('the golden small model, built-in retrieval against a poses-JSON database: finite poses, exports that read back', async () => {
    const tmp = mkdtempSync(join(tmpdir(), 'r3-visloc-'));
    const dbDir = join(tmp, 'db');
    const qDir = join(tmp, 'q');
    mkdirSync(dbDir);
    mkdirSync(qDir);
    const gt = loadGt('tum_fr3_long_office');
    const views = gt.views.filter((v) => v.image.startsWith('rgb_1hz/'));
    const dbViews = [0, 3, 6, 9].map((i) => views[i]);
    for (const v of dbViews) copyFileSync(join(tum, v.image), join(dbDir, v.image.split('/')[1]));
    writeFileSync(
      join(dbDir, 'poses.json'),
      writePosesJson({ frames: dbViews.map((v) => ({ name: v.image.split('/')[1], camToWorld: camToWorldOf(v) })) }),
    );
    for (const i of [2, 5]) copyFileSync(join(tum, views[i].image), join(qDir, views[i].image.split('/')[1]));
    const exportsDir = join(tmp, 'out');
    const r = await runCli(
      'visloc',
      '--db',
      dbDir,
      '--queries',
      qDir,
      '--model',
      join(smallModelDir, 'model.safetensors'),
      '--retrieve',
      '2',
      '--res',
      '224',
      '--json',
      '--threads',
      '1',
      '--tum',
      join(tmp, 't.txt'),
      '--colmap',
      exportsDir,
      '--poses-json',
      join(tmp, 'p.json'),
    );
    expect(r.status, r.stderr).toBe(0);
    const out = JSON.parse(r.stdout) as { queries: JsonQuery[]; database: { format: string } };
    expect(out.database.format).toBe('poses JSON');
    expect(out.queries).toHaveLength(2);
    for (const q of out.queries) {
      expect(q.camToWorld.flat().every(Number.isFinite)).toBe(true);
      expect(q.database).toHaveLength(2);
      expect(q.error).toBeUndefined(); // plain query folder: no GT
    }
    const tumOut = readTum(readFileSync(join(tmp, 't.txt'), 'utf8'));
    const poses = readPosesJson(readFileSync(join(tmp, 'p.json'), 'utf8')).frames;
    const colmap = readColmapText({
      camerasTxt: readFileSync(join(exportsDir, 'cameras.txt'), 'utf8'),
      imagesTxt: readFileSync(join(exportsDir, 'images.txt'), 'utf8'),
    });
    expect(poses.filter((f) => f.keyframe)).toHaveLength(4);
    out.queries.forEach((q, i) => {
      expect(maxAbsDiff(tumOut[i].camToWorld, q.camToWorld)).toBeLessThan(1e-9);
      expect(maxAbsDiff(poses[4 + i].camToWorld, q.camToWorld)).toBeLessThan(1e-12);
      expect(maxAbsDiff(colmap.images[i].camToWorld, q.camToWorld)).toBeLessThan(1e-9);
    });
    expect(colmap.cameras[0]).toMatchObject({ width: 640, height: 480 });
  });

  it('bad inputs end in one clear line with exit code 2', async () => {
    expect((await runCli('visloc', '--queries', strecha, '--oracle')).stderr).toMatch(/--db DB is required/);
    expect((await runCli('visloc', '--db', '/nonexistent', '--queries', strecha, '--oracle')).stderr).toMatch(
      /no such database folder/,
    );
    const both = await runCli(
      'visloc',
      '--db',
      strecha,
      '--queries',
      strecha,
      '--oracle',
      '--pairs',
      'x',
      '--retrieve',
      '2',
    );
    expect(both.status).toBe(2);
    expect(both.stderr).toMatch(/--pairs FILE or --retrieve K, not both/);
    const runtime = await runCli('visloc', '--db', strecha, '--queries', strecha, '--model', 'm', '--runtime', 'gpu');
    expect(runtime.status).toBe(2);
    expect(runtime.stderr).toMatch(/--runtime must be node or web, got 'gpu'/);
    const oracleRuntime = await runCli('visloc', '--db', strecha, '--queries', strecha, '--oracle', '--runtime', 'web');
    expect(oracleRuntime.stderr).toMatch(/--runtime applies to --model, not --oracle/);
    const plain = await runCli('visloc', '--db', strecha, '--queries', join(tum, 'rgb_1hz'), '--oracle');
    expect(plain.stderr).toMatch(/--oracle needs posed queries/);
    expect(readdirSync(strecha)).toContain('gt.json'); // nothing written into the data
  });
});

describe('reloc3r eval --visloc', () => {
  it('--oracle gives 0 error and 100% within every threshold (TUM, each view against the others)', async () => {
    const r = await runCli('eval', '--visloc', '--db', tum, '--queries', tum, '--oracle', '--json');
    expect(r.status, r.stderr).toBe(0);
    const out = JSON.parse(r.stdout) as {
      queries: number;
      median: { t_m: number; r_deg: number };
      within: Record<string, number>;
    };
    expect(out.queries).toBe(33);
    expect(out.median.t_m).toBeLessThan(1e-9);
    expect(out.median.r_deg).toBeLessThan(1e-6);
    expect(Object.values(out.within)).toEqual([1, 1, 1, 1]);
  });

  it('refuses --data with --visloc and --db without it', async () => {
    expect((await runCli('eval', '--visloc', '--data', tum, '--db', tum, '--queries', tum, '--oracle')).stderr).toMatch(
      /not --data/,
    );
    expect((await runCli('eval', '--data', tum, '--db', tum, '--oracle')).stderr).toMatch(
      /--db applies to --visloc only/,
    );
  });
});
