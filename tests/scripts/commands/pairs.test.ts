/**
 * `reloc3r pairs --from-poses` on the Strecha fountain (11 images, each against the others), checked against the
 * rule computed here from gt.json's world -> camera matrices directly, and round-tripped through `reloc3r visloc
 * --oracle --pairs ... --pairs-out` and `reloc3r eval --visloc --reference-pairs`. No network runs.
 */
import { mkdtempSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import { dataDir } from '../../support/paths.ts';
import { loadGt, type GtView } from '../../support/real-gt.ts';
import { expectOneLineError, runCli } from '../../support/run-cli.ts';

const strecha = join(dataDir, 'strecha_fountain_p11');

/** Camera centre -Rᵀt and optical axis (the third row of R: camera z in world coordinates) of a gt.json view. */
function centreAndAxis(v: GtView): { c: number[]; z: number[] } {
  const R = v.T_cw.slice(0, 3).map((r) => r.slice(0, 3));
  const t = v.T_cw.slice(0, 3).map((r) => r[3]);
  const c = [0, 1, 2].map((j) => -(R[0][j] * t[0] + R[1][j] * t[1] + R[2][j] * t[2]));
  const n = Math.hypot(...R[2]);
  return { c, z: R[2].map((x) => x / n) };
}

interface PairsJson {
  top: number;
  maxAngleDeg: number;
  pairs: { query: string; database: string[] }[];
}

describe('reloc3r pairs --from-poses', () => {
  it('lists, per query, the nearest centres among the images within 30 degrees of its optical axis', async () => {
    const r = await runCli('pairs', '--from-poses', '--db', strecha, '--top', '3', '--json');
    expect(r.status, r.stderr).toBe(0);
    const out = JSON.parse(r.stdout) as PairsJson;
    expect(out).toMatchObject({ top: 3, maxAngleDeg: 30 });
    const views = loadGt('strecha_fountain_p11').views;
    const geo = new Map(views.map((v) => [v.image, centreAndAxis(v)]));
    expect(out.pairs.map((p) => p.query)).toEqual(views.map((v) => v.image));
    for (const { query, database } of out.pairs) {
      const q = geo.get(query)!;
      const candidates = views
        .filter((v) => v.image !== query)
        .map((v) => {
          const g = geo.get(v.image)!;
          const cos = q.z.reduce((s, x, i) => s + x * g.z[i], 0);
          return {
            name: v.image,
            deg: (Math.acos(Math.min(1, cos)) * 180) / Math.PI,
            dist: Math.hypot(...g.c.map((x, i) => x - q.c[i])),
          };
        })
        .filter((x) => x.deg <= 30)
        .sort((a, b) => a.dist - b.dist);
      expect(database, query).toEqual(candidates.slice(0, 3).map((x) => x.name));
    }
    // Some views (the ends of the fountain's arc) have fewer than 3 neighbours within 30 degrees.
    expect(out.pairs.some((p) => p.database.length < 3)).toBe(true);
    expect(out.pairs.every((p) => p.database.length >= 1)).toBe(true);
  });

  it('its file is used exactly as listed by visloc --oracle (--pairs-out writes it back), recall 1, error 0', async () => {
    const tmp = mkdtempSync(join(tmpdir(), 'r3-pairs-'));
    const listed = join(tmp, 'poses.txt');
    const used = join(tmp, 'used.txt');
    expect((await runCli('pairs', '--from-poses', '--db', strecha, '--top', '2', '--out', listed)).status).toBe(0);
    const text = readFileSync(listed, 'utf8');
    expect(text).toMatch(/^images\/0000\.jpg images\/\d{4}\.jpg\n/);
    const v = await runCli(
      'visloc',
      '--db',
      strecha,
      '--queries',
      strecha,
      '--oracle',
      '--pairs',
      listed,
      '--pairs-out',
      used,
    );
    expect(v.status, v.stderr).toBe(0);
    expect(readFileSync(used, 'utf8')).toBe(text);
    const e = await runCli(
      'eval',
      '--visloc',
      '--db',
      strecha,
      '--queries',
      strecha,
      '--oracle',
      '--pairs',
      listed,
      '--reference-pairs',
      listed,
      '--json',
    );
    expect(e.status, e.stderr).toBe(0);
    const report = JSON.parse(e.stdout) as {
      reference: { meanRecall: number; queriesScored: number };
      median: { t_m: number; r_deg: number };
      perQuery: { error: { t_m: number; r_deg: number } }[];
    };
    expect(report.reference).toMatchObject({ meanRecall: 1, queriesScored: 11 });
    for (const q of report.perQuery) {
      expect(q.error.t_m).toBeLessThan(1e-9);
      expect(q.error.r_deg).toBeLessThan(1e-6);
    }
  });

  it('bad inputs end in one clear line with exit code 2', async () => {
    const tmp = mkdtempSync(join(tmpdir(), 'r3-pairs-'));
    for (const [args, message] of [
      [['--db', strecha, '--top', '2'], /give --from-poses/],
      [['--from-poses', '--top', '2'], /--db DB is required/],
      [['--from-poses', '--db', strecha], /--top K is required/],
      [['--from-poses', '--db', strecha, '--top', '0'], /--top must be a positive integer, got '0'/],
      [['--from-poses', '--db', strecha, '--top', '2', '--max-angle', '200'], /--max-angle .* 0\.\.180, got '200'/],
      [['--from-poses', '--db', strecha, '--top', '2', '--json', '--out', join(tmp, 'x')], /--out FILE or --json/],
      [
        ['--from-poses', '--db', join(dataDir, 'scannet_sample'), '--top', '2'],
        /pairs only: a database needs posed "views"/,
      ],
      [
        ['--from-poses', '--db', strecha, '--queries', join(dataDir, 'tum_fr3_long_office', 'rgb_30hz'), '--top', '2'],
        /need posed queries/,
      ],
    ] as const) {
      const r = await runCli('pairs', ...args);
      expectOneLineError(r, message);
    }
  });
});
