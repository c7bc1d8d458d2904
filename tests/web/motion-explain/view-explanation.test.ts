/** explainViews and motionOverlayData: src/geometry's numbers under the views' names, robust inliers included. */
import { describe, expect, it } from 'vitest';
import { multiply4, rigidFromRt, translationOf, type Mat4Rows } from '../../../src/geometry/mat4.ts';
import { averageMotion } from '../../../src/geometry/motion-averaging.ts';
import { distanceToLine } from '../../../src/geometry/motion-diagnostics.ts';
import { robustAverageMotion } from '../../../src/geometry/robust-motion-averaging.ts';
import { exactHead, rotX, rotY } from '../../support/synthetic-poses.ts';
import { explainViews, motionOverlayData, paletteColor } from '../../../web/motion-explain/view-explanation.ts';

describe('explainViews', () => {
  const query = rigidFromRt(rotY(12), [0.4, 0.1, 2]);
  const db: Mat4Rows[] = [
    rigidFromRt(rotY(0), [0, 0, 0]),
    rigidFromRt(rotY(-20), [1, 0, 0]),
    rigidFromRt(rotY(15), [-1, 0.2, 0.5]),
    rigidFromRt(rotX(10), [0.5, -1, 0]),
  ];
  const heads = db.map((d, i) => exactHead(d, query, 0.5 + i));
  heads[1][0][3] += 0.1; // a slightly wrong direction: distances are not all zero
  heads[2] = multiply4(heads[2], rigidFromRt(rotX(40), [0.8, 0.3, 0])); // a bad head
  const views = ['a.jpg', 'b.jpg', 'c.jpg', 'd.jpg'].map((label, i) => ({ label, color: paletteColor(i) }));

  it('plain averaging: centre and conditioning are averageMotion’s; each distance is the point-to-ray distance', () => {
    const e = explainViews(views, db, heads);
    const avg = averageMotion(db, heads);
    expect(e.camToWorld).toEqual(avg.camToWorld);
    expect(e.centre).toEqual(translationOf(avg.camToWorld));
    expect(e.conditioning).toBe(avg.conditioning);
    expect(e.degenerate).toBe(avg.degenerate);
    expect(e.robust).toBe(false);
    expect(e.views).toBe(views);
    expect(e.rays.map((r) => r.view)).toEqual([0, 1, 2, 3]);
    e.rays.forEach((r, i) => {
      expect(r.origin).toEqual(translationOf(db[i]));
      const towards = translationOf(avg.candidates[i]).map((x, k) => x - r.origin[k]);
      const n = Math.hypot(...towards);
      r.direction.forEach((x, k) => expect(x).toBeCloseTo(towards[k] / n, 12));
      expect(r.distanceToCentre).toBeCloseTo(distanceToLine(e.centre, r.origin, r.direction), 15);
      expect(r.inlier).toBe(true);
    });
  });

  it('robust: the result is robustAverageMotion’s; the left-out view is flagged, dashed, and has no triad', () => {
    const robust = robustAverageMotion(db, heads);
    expect(robust.inliers).toEqual([0, 1, 3]);
    const e = explainViews(views, db, heads, robust.inliers);
    expect(e.robust).toBe(true);
    expect(e.camToWorld).toEqual(robust.camToWorld);
    expect(e.conditioning).toBe(robust.conditioning);
    expect(e.rays.map((r) => r.inlier)).toEqual([true, true, false, true]);
    const o = motionOverlayData(e, 0.07);
    expect(o.rays.map((r) => r.outlier ?? false)).toEqual([false, false, true, false]);
    expect(o.rays.map((r) => r.color)).toEqual([0, 1, 2, 3].map(paletteColor));
    expect(o.rotationCandidates.map((c) => c.color)).toEqual([0, 1, 3].map(paletteColor));
    expect(o.centre).toEqual(e.centre);
    expect(o.axesLength).toBe(0.07);
  });

  it('names must match the views', () => {
    expect(() => explainViews(views.slice(1), db, heads)).toThrow(/3 views named but 4 database poses/);
  });
});
