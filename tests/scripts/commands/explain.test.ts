import { spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { beforeAll, describe, expect, it } from 'vitest';
import { helpRow, MODEL_HELP, RES_HELP } from '../../../scripts/cli-options.ts';
import { readNpy } from '../../support/npy.ts';
import { smallModelDir } from '../../support/paths.ts';
import { expectOneLineError, runCli } from '../../support/run-cli.ts';

const img = (name: string) => join(smallModelDir, 'images', name);
const render = JSON.parse(readFileSync(img('render_gt.json'), 'utf8')) as Record<string, number[][]>;

function explain(...args: string[]) {
  return spawnSync(process.execPath, ['bin/reloc3r.mjs', 'explain', ...args], {
    encoding: 'utf8',
    env: { ...process.env, RELOC3R_CACHE: mkdtempSync(join(tmpdir(), 'r3-cache-')) },
  });
}

const mul = (a: number[][], b: number[][]) =>
  a.map((r) => b[0].map((_, j) => r.reduce((s, x, k) => s + x * b[k][j], 0)));
const tr = (a: number[][]) => a[0].map((_, j) => a.map((r) => r[j]));
const deg = (x: number) => (x * 180) / Math.PI;

describe('reloc3r explain (small golden model, 224)', () => {
  let out: Record<string, unknown>;
  let gtPath: string;
  beforeAll(() => {
    const dir = mkdtempSync(join(tmpdir(), 'r3-explain-'));
    gtPath = join(dir, 'gt.json');
    const frames = [
      { name: 'view1.png', camToWorld: render.c2w_view1 },
      { name: 'view2.png', camToWorld: render.c2w_view2 },
    ];
    writeFileSync(gtPath, JSON.stringify({ format: 'reloc3r-poses', version: 1, frames }));
    const r = explain(
      img('view1.png'),
      img('view2.png'),
      '--model',
      smallModelDir,
      '--res',
      '224',
      '--intrinsics',
      '500,500,319.5,239.5',
      '--gt',
      gtPath,
      '--json',
    );
    expect(r.stderr).toContain("ground truth: poses JSON 'gt.json': 'view1.png' (by base name)");
    expect(r.status).toBe(0);
    const lines = r.stdout.trim().split('\n');
    expect(lines).toHaveLength(1);
    out = JSON.parse(lines[0]) as Record<string, unknown>;
  }, 240_000);

  it('prints exactly the listed fields', () => {
    expect(Object.keys(out).sort()).toEqual(
      ['F_2from1', 'epipole1', 'epipole2', 'gt', 'intrinsics1', 'intrinsics2', 'view1', 'view2'].sort(),
    );
    expect(Object.keys(out.view1 as object).sort()).toEqual(['R', 'det', 'rot9', 'rowNormalized', 'svd', 't']);
    expect(Object.keys(out.gt as object).sort()).toEqual(['F_2from1', 'rotationErrorDeg', 'translationErrorDeg']);
  });

  it('per head: rot9 = golden raw_rot9, U diag(S) Vᵀ = rowNormalizedᵀ, R = golden pose rotation', () => {
    const rot9 = readNpy(join(smallModelDir, 'case-224', 'raw_rot9.npy')).data;
    const poses = [
      readNpy(join(smallModelDir, 'case-224', 'pose1_view1_head_1to2.npy')).data,
      readNpy(join(smallModelDir, 'case-224', 'pose2_view2_head_2to1.npy')).data,
    ];
    (['view1', 'view2'] as const).forEach((v, k) => {
      const h = out[v] as {
        rot9: number[];
        rowNormalized: number[][];
        svd: { U: number[][]; S: number[]; V: number[][] };
        det: number;
        R: number[][];
      };
      h.rot9.forEach((x, i) => expect(Math.abs(x - rot9[9 * k + i])).toBeLessThan(2e-3));
      const { U, S, V } = h.svd;
      const usv = mul(
        mul(U, [
          [S[0], 0, 0],
          [0, S[1], 0],
          [0, 0, S[2]],
        ]),
        tr(V),
      );
      const nt = tr(h.rowNormalized);
      usv.forEach((r, i) => r.forEach((x, j) => expect(Math.abs(x - nt[i][j])).toBeLessThan(1e-12)));
      h.R.forEach((r, i) => r.forEach((x, j) => expect(Math.abs(x - poses[k][4 * i + j])).toBeLessThan(2e-3)));
      expect(Math.abs(h.det)).toBeCloseTo(1, 9);
    });
  });

  it('intrinsics as typed; F_2from1 has every projected scene point on its lines (x2ᵀ F x1 = 0 on the GT F)', () => {
    const K1 = out.intrinsics1 as { K: number[][]; source: string; width: number };
    expect(K1.K).toEqual([
      [500, 0, 319.5],
      [0, 500, 239.5],
      [0, 0, 1],
    ]);
    expect(K1.source).toBe('typed');
    expect(K1.width).toBe(640);
    // The GT F: a point in camera 1 projected into both views (independently of the code under test).
    const gtF = (out.gt as { F_2from1: number[][] }).F_2from1;
    const c1 = render.c2w_view1;
    const c2 = render.c2w_view2;
    const Xw = [0.3, -0.2, 4];
    const toCam = (c: number[][], X: number[]) => {
      const d = [0, 1, 2].map((i) => X[i] - c[i][3]);
      return [0, 1, 2].map((j) => c[0][j] * d[0] + c[1][j] * d[1] + c[2][j] * d[2]);
    };
    const px = (X: number[]) => [(500 * X[0]) / X[2] + 319.5, (500 * X[1]) / X[2] + 239.5, 1];
    const x1 = px(toCam(c1, Xw));
    const x2 = px(toCam(c2, Xw));
    const Fx1 = [0, 1, 2].map((i) => gtF[i][0] * x1[0] + gtF[i][1] * x1[1] + gtF[i][2]);
    expect(Math.abs(Fx1[0] * x2[0] + Fx1[1] * x2[1] + Fx1[2]) / Math.hypot(Fx1[0], Fx1[1])).toBeLessThan(1e-6);
    expect(out.epipole1).toHaveProperty('pixel');
  });

  it('errors vs GT = the geodesic and direction angles of the golden view-2 pose against the render GT', () => {
    const g = readNpy(join(smallModelDir, 'case-224', 'pose2_view2_head_2to1.npy')).data;
    const Rp = [0, 1, 2].map((i) => [0, 1, 2].map((j) => g[4 * i + j]));
    const tp = [g[3], g[7], g[11]];
    // GT T_1from2 = inv(c2w_1) c2w_2: R = R1ᵀ R2, t = R1ᵀ (C2 - C1).
    const R1 = render.c2w_view1.slice(0, 3).map((r) => r.slice(0, 3));
    const R2 = render.c2w_view2.slice(0, 3).map((r) => r.slice(0, 3));
    const Rg = mul(tr(R1), R2);
    const dC = [0, 1, 2].map((i) => render.c2w_view2[i][3] - render.c2w_view1[i][3]);
    const tg = tr(R1).map((r) => r[0] * dC[0] + r[1] * dC[1] + r[2] * dC[2]);
    const Rd = mul(tr(Rp), Rg);
    const rotErr = deg(Math.acos(Math.min(1, (Rd[0][0] + Rd[1][1] + Rd[2][2] - 1) / 2)));
    const cos = (tp[0] * tg[0] + tp[1] * tg[1] + tp[2] * tg[2]) / (Math.hypot(...tp) * Math.hypot(...tg));
    const gt = out.gt as { rotationErrorDeg: number; translationErrorDeg: number };
    expect(gt.rotationErrorDeg).toBeCloseTo(rotErr, 1);
    expect(gt.translationErrorDeg).toBeCloseTo(deg(Math.acos(cos)), 1);
  });

  it('bad options end in one clear line', () => {
    const both = explain(
      img('view1.png'),
      img('view2.png'),
      '--model',
      smallModelDir,
      '--fov',
      '60',
      '--intrinsics',
      '1,1,1,1',
    );
    expect(both.status).toBe(2);
    expect(both.stderr).toMatch(/--intrinsics or --fov, not both/);
    const bad = explain(img('view1.png'), img('view2.png'), '--model', smallModelDir, '--intrinsics', '1,2,3');
    expect(bad.stderr).toMatch(/--intrinsics: expected 4 numbers/);
    const gt = explain(img('view1.png'), img('view2.png'), '--model', smallModelDir, '--gt', '/nonexistent/x.json');
    expect(gt.stderr).toMatch(/--gt: no such file/);
  });
});

describe('reloc3r explain: --model and --res are the shared options (scripts/cli-options.ts)', () => {
  it('help shows the shared --model and --res text', async () => {
    const r = await runCli('explain', '--help');
    expect(r.status).toBe(0);
    expect(r.stdout).toContain(helpRow('--model', 14, MODEL_HELP));
    expect(r.stdout).toContain(helpRow('--res', 14, RES_HELP));
  });

  it('a missing --model and a bad --res end in the shared one-line messages', async () => {
    const images = [img('view1.png'), img('view2.png')];
    expectOneLineError(await runCli('explain', ...images), /^reloc3r explain: --model is required \(/);
    expectOneLineError(
      await runCli('explain', ...images, '--model', smallModelDir, '--res', '300'),
      /^reloc3r explain: --res must be 224 or 512, got '300'$/,
    );
  });
});
