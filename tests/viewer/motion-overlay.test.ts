/** MotionOverlay: the drawn rays start at the database centres and run along the explanation's directions. */
import { describe, expect, it } from 'vitest';
import { LineDashedMaterial, type LineSegments, type Mesh } from 'three';
import { invertRigid, multiply4, rigidFromRt } from '../../src/geometry/mat4.ts';
import { explainMotionAverage } from '../../src/geometry/motion-diagnostics.ts';
import { MotionOverlay } from '../../src/viewer/motion-overlay.ts';

const rotY = (deg: number) => {
  const a = (deg * Math.PI) / 180;
  return [
    [Math.cos(a), 0, Math.sin(a)],
    [0, 1, 0],
    [-Math.sin(a), 0, Math.cos(a)],
  ];
};

describe('MotionOverlay', () => {
  const db = [rigidFromRt(rotY(0), [0, 0, 0]), rigidFromRt(rotY(-15), [1, 0.2, 0])];
  const query = rigidFromRt(rotY(10), [0.3, -0.1, 1.8]);
  const rel = db.map((d) => multiply4(invertRigid(d), query));
  rel[1][0][3] += 0.05; // a little noise so the rays miss each other
  const e = explainMotionAverage(db, rel);
  const overlay = new MotionOverlay({
    rays: e.rays.map((r, i) => ({ ...r, color: i ? 0x00ff00 : 0xff0000 })),
    centre: e.centre,
    rotationCandidates: e.rotationCandidates.map((rotation) => ({ rotation, color: 0xffffff })),
    axesLength: 0.2,
  });

  it('rays start at the database centres and point along the result directions, past the centre', () => {
    overlay.drawnRays.forEach((seg, i) => {
      expect(seg.start).toEqual(e.rays[i].origin);
      const d = seg.end.map((x, k) => x - seg.start[k]);
      const n = Math.hypot(...d);
      d.forEach((x, k) => expect(x / n).toBeCloseTo(e.rays[i].direction[k], 12));
      const toCentre = Math.hypot(...e.centre.map((x, k) => x - seg.start[k]));
      expect(n).toBeGreaterThan(toCentre);
    });
  });

  it('the three.js line vertices are those rays with y and z flipped (OpenCV -> three.js)', () => {
    const lines = overlay.object.children.filter((o) => o.name === 'ray') as LineSegments[];
    expect(lines).toHaveLength(2);
    lines.forEach((line, i) => {
      const p = Array.from(line.geometry.getAttribute('position').array);
      const { start, end } = overlay.drawnRays[i];
      const expected = [start[0], -start[1], -start[2], end[0], -end[1], -end[2]];
      p.forEach((x, k) => expect(x).toBeCloseTo(expected[k], 6));
    });
    const centre = overlay.object.children.find((o) => o.name === 'centre') as Mesh;
    expect(centre.position.toArray()).toEqual([e.centre[0], -e.centre[1], -e.centre[2]].map((x) => x + 0));
  });

  it('perpendiculars end on their rays at the centre distance; one axes triad per candidate', () => {
    const perps = overlay.object.children.filter((o) => o.name === 'perpendicular') as LineSegments[];
    perps.forEach((line, i) => {
      const p = Array.from(line.geometry.getAttribute('position').array);
      const length = Math.hypot(p[3] - p[0], p[4] - p[1], p[5] - p[2]);
      expect(length).toBeCloseTo(e.rays[i].distanceToCentre, 6);
    });
    expect(Math.max(...e.rays.map((r) => r.distanceToCentre))).toBeGreaterThan(1e-4);
    expect(overlay.object.children.filter((o) => o.name === 'rotation-candidate')).toHaveLength(2);
    overlay.dispose();
  });

  it('a ray the averaging left out is drawn dashed along the same line', () => {
    const withOutlier = new MotionOverlay({
      rays: e.rays.map((r, i) => ({ ...r, color: 0xff0000, outlier: i === 1 })),
      centre: e.centre,
      rotationCandidates: [],
      axesLength: 0.2,
    });
    const names = withOutlier.object.children.filter((o) => /ray$/.test(o.name)).map((o) => o.name);
    expect(names).toEqual(['ray', 'outlier-ray']);
    const dashed = withOutlier.object.children.find((o) => o.name === 'outlier-ray') as LineSegments;
    expect(dashed.material).toBeInstanceOf(LineDashedMaterial);
    expect(dashed.geometry.getAttribute('lineDistance')).toBeDefined();
    expect(withOutlier.drawnRays[1].start).toEqual(e.rays[1].origin);
    withOutlier.dispose();
  });
});
