/** explainMotionAverage: rays, distances, candidate angles and the degeneracy reason on synthetic scenes. */
import { describe, expect, it } from 'vitest';
import { invertRigid, multiply4, rigidFromRt, type Mat4Rows } from '../../src/geometry/mat4.ts';
import { explainMotionAverage, ROTATION_DISAGREEMENT_DEG } from '../../src/geometry/motion-diagnostics.ts';
import { robustAverageMotion } from '../../src/geometry/robust-motion-averaging.ts';

/** Rotation about a unit axis by `deg` (Rodrigues, written out here independently of src/geometry). */
function axisAngle(axis: number[], deg: number): number[][] {
  const n = Math.hypot(...axis);
  const [x, y, z] = axis.map((a) => a / n);
  const t = (deg * Math.PI) / 180;
  const c = Math.cos(t);
  const s = Math.sin(t);
  const C = 1 - c;
  return [
    [c + x * x * C, x * y * C - z * s, x * z * C + y * s],
    [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
    [z * x * C - y * s, z * y * C + x * s, c + z * z * C],
  ];
}

const db: Mat4Rows[] = [
  rigidFromRt(axisAngle([0, 1, 0], 0), [0, 0, 0]),
  rigidFromRt(axisAngle([0, 1, 0], -20), [1, 0, 0]),
];

/** What the network would output for an exact scene: T_dbFromQuery = inv(db) · query, translation rescaled. */
function relative(dbCamToWorld: Mat4Rows, queryCamToWorld: Mat4Rows, scale: number): Mat4Rows {
  const T = multiply4(invertRigid(dbCamToWorld), queryCamToWorld);
  return T.map((row, r) => row.map((v, c) => (c === 3 && r < 3 ? v * scale : v)));
}

describe('explainMotionAverage', () => {
  const query = rigidFromRt(axisAngle([0.2, 1, 0.1], 12), [0.4, 0.1, 2]);

  it('exact scene: rays start at the database centres and point at the query; distances 0; candidates agree', () => {
    const e = explainMotionAverage(db, [relative(db[0], query, 0.3), relative(db[1], query, 2.5)]);
    expect(e.rays.map((r) => r.origin)).toEqual([
      [0, 0, 0],
      [1, 0, 0],
    ]);
    const toQuery = (c: number[]) => {
      const v = [0.4 - c[0], 0.1 - c[1], 2 - c[2]];
      const n = Math.hypot(...v);
      return v.map((x) => x / n);
    };
    e.rays.forEach((r) => r.direction.forEach((x, k) => expect(x).toBeCloseTo(toQuery(r.origin)[k], 12)));
    e.rays.forEach((r) => expect(r.distanceToCentre).toBeLessThan(1e-12));
    e.centre.forEach((x, k) => expect(x).toBeCloseTo([0.4, 0.1, 2][k], 12));
    expect(e.maxCandidateAngleDeg).toBeLessThan(1e-6);
    expect(e.rotationsDisagree).toBe(false);
    expect(e.reason).toBe('ok');
    expect(e.degenerate).toBe(false);
  });

  it('noisy heads: distances equal the point-to-line distance computed here; candidate angle = the rotation noise', () => {
    const noisyRotation = rigidFromRt(axisAngle([0, 0, 1], 8), [0, 0, 0]);
    const T1 = multiply4(relative(db[1], query, 1), noisyRotation); // rotation off by 8°, translation unchanged
    const T0 = relative(db[0], query, 1);
    T0[1][3] += 0.15; // translation direction off, out of the plane of the other ray
    const e = explainMotionAverage(db, [T0, T1]);
    expect(e.candidateAnglesDeg[0][1]).toBeCloseTo(8, 9);
    expect(e.candidateAnglesDeg[1][0]).toBeCloseTo(8, 9);
    expect(e.rotationsDisagree).toBe(8 > ROTATION_DISAGREEMENT_DEG);
    // Independent distance: |w - (w·d) d| with w = centre - origin.
    for (const r of e.rays) {
      const w = e.centre.map((x, k) => x - r.origin[k]);
      const along = w.reduce((s, x, k) => s + x * r.direction[k], 0);
      const perp = w.map((x, k) => x - along * r.direction[k]);
      expect(r.distanceToCentre).toBeCloseTo(Math.hypot(...perp), 12);
    }
    expect(Math.max(...e.rays.map((r) => r.distanceToCentre))).toBeGreaterThan(1e-3);
    // The centre minimises the summed squared distances: moving it in any axis direction increases the sum.
    const cost = (x: number[]) =>
      e.rays.reduce((s, r) => {
        const w = x.map((v, k) => v - r.origin[k]);
        const a = w.reduce((t, v, k) => t + v * r.direction[k], 0);
        return s + w.reduce((t, v, k) => t + (v - a * r.direction[k]) ** 2, 0);
      }, 0);
    for (let k = 0; k < 3; k++)
      for (const step of [-1e-4, 1e-4]) {
        const moved = e.centre.map((v, j) => (j === k ? v + step : v));
        expect(cost(moved)).toBeGreaterThan(cost(e.centre));
      }
  });

  it('collinear set (the query on the line through both database cameras) is flagged and explained', () => {
    const onLine = rigidFromRt(axisAngle([0, 1, 0], 5), [2.5, 0, 0]);
    const e = explainMotionAverage(db, [relative(db[0], onLine, 1), relative(db[1], onLine, 1)]);
    expect(e.degenerate).toBe(true);
    expect(e.reason).toBe('parallel-rays');
    expect(e.conditioning).toBeLessThan(e.degenerateBelow);
    expect(e.explanation).toMatch(/nearly parallel/);
    expect(e.explanation).toMatch(/moved along the line through the database cameras/);
  });

  it('one database view with a direction is too few rays', () => {
    const T = relative(db[0], query, 1);
    const zero = relative(db[1], query, 0);
    const e = explainMotionAverage(db, [T, zero]);
    expect(e.rays).toHaveLength(1);
    expect(e.rays[0].view).toBe(0);
    expect(e.reason).toBe('too-few-rays');
    expect(e.degenerate).toBe(true);
  });

  describe('robust inliers', () => {
    // Four database cameras around the query; view 2's head is 40° off in rotation and points elsewhere.
    const four: Mat4Rows[] = [
      ...db,
      rigidFromRt(axisAngle([0, 1, 0], 15), [-1, 0.2, 0.5]),
      rigidFromRt(axisAngle([1, 0, 0], 10), [0.5, -1, 0]),
    ];
    const heads = four.map((d, i) => relative(d, query, 0.5 + i));
    heads[2] = multiply4(heads[2], rigidFromRt(axisAngle([1, 1, 0], 40), [0.8, 0.3, 0]));

    it('the robust choice: centre, rotation and conditioning are robustAverageMotion’s; the outlier is flagged', () => {
      const robust = robustAverageMotion(four, heads);
      expect(robust.inliers).toEqual([0, 1, 3]);
      const e = explainMotionAverage(four, heads, { inliers: robust.inliers });
      expect(e.camToWorld).toEqual(robust.camToWorld);
      expect(e.conditioning).toBe(robust.conditioning);
      expect(e.degenerate).toBe(robust.degenerate);
      expect(e.inliers).toEqual([0, 1, 3]);
      expect(e.rays.map((r) => r.inlier)).toEqual([true, true, false, true]);
      expect(e.rotationCandidates).toHaveLength(4);
      // Inliers: exact heads, so on their rays and at their rotation; the outlier is far from both.
      for (const r of e.rays) {
        if (r.inlier) expect(r.distanceToCentre).toBeLessThan(1e-9);
        else expect(r.distanceToCentre).toBeGreaterThan(0.1);
      }
      expect(e.candidateToAverageDeg[2]).toBeCloseTo(40, 6);
      expect(e.maxCandidateAngleDeg).toBeLessThan(1e-6); // among the views used
      expect(e.rotationsDisagree).toBe(false);
    });

    it('without inliers every view is used (the plain average); bad inlier lists are refused', () => {
      const e = explainMotionAverage(four, heads);
      expect(e.inliers).toEqual([0, 1, 2, 3]);
      expect(e.maxCandidateAngleDeg).toBeCloseTo(40, 6);
      expect(() => explainMotionAverage(four, heads, { inliers: [] })).toThrow(/inliers must be distinct/);
      expect(() => explainMotionAverage(four, heads, { inliers: [4] })).toThrow(/\[0, 4\)/);
    });
  });
});
