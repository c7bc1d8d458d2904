/** explainQuery on a map result: database images by name, in retrieval order, robust inliers; equal to src/geometry. */
import { describe, expect, it } from 'vitest';
import { multiply4, rigidFromRt, type Mat4Rows } from '../../../../src/geometry/mat4.ts';
import { averageMotion } from '../../../../src/geometry/motion-averaging.ts';
import { explainMotionAverage } from '../../../../src/geometry/motion-diagnostics.ts';
import { robustAverageMotion } from '../../../../src/geometry/robust-motion-averaging.ts';
import type { LocalizedQueryData } from '../../../../src/worker/protocol.ts';
import { explainQuery } from '../../../../web/map/explain/query-explanation.ts';
import { paletteColor } from '../../../../web/motion-explain/view-explanation.ts';
import { exactHead, rotY } from '../../../support/synthetic-poses.ts';

const database = ['d0.png', 'd1.png', 'd2.png', 'd3.png', 'd4.png'].map((name, i) => ({
  name,
  camToWorld: rigidFromRt(rotY(-10 * i), [i * 0.5, 0.1 * (i % 2), 0.2 * i]),
}));
const truth = rigidFromRt(rotY(-12), [0.9, 0.05, 1.6]);
const retrieved = [3, 0, 4, 1];
const heads: Mat4Rows[] = retrieved.map((d, k) => exactHead(database[d].camToWorld, truth, 0.4 + k));
heads[2] = multiply4(heads[2], rigidFromRt(rotY(35), [0.5, 0.4, 0])); // d4's head is off

function result(inliers: number[] | null): LocalizedQueryData {
  const poses = retrieved.map((d) => database[d].camToWorld);
  const avg = inliers ? robustAverageMotion(poses, heads) : averageMotion(poses, heads);
  return {
    index: 0,
    name: 'q.png',
    camToWorld: avg.camToWorld,
    retrieved: retrieved.map((index) => ({ index, score: 0.9, name: database[index].name })),
    inliers,
    degenerate: avg.degenerate,
    conditioning: avg.conditioning,
    maxRayAngleDeg: avg.maxRayAngleDeg,
    signConsistent: avg.signConsistent,
    T_dbFromQuery: heads,
    timingsMs: { retrieval: 0, encode: 0, databaseEncode: 0, decode: [0, 0, 0, 0], average: 0, total: 0 },
  };
}

describe('explainQuery', () => {
  it('plain averaging: names in retrieval order, the centre is the result’s, numbers are explainMotionAverage’s', () => {
    const r = result(null);
    const e = explainQuery(r, database)!;
    expect(e.views.map((v) => v.label)).toEqual(['d3.png', 'd0.png', 'd4.png', 'd1.png']);
    expect(e.views.map((v) => v.color)).toEqual([0, 1, 2, 3].map(paletteColor));
    expect(e.views.map((v) => v.tag)).toEqual(['#1', '#2', '#3', '#4']);
    expect(e.camToWorld).toEqual(r.camToWorld);
    const ref = explainMotionAverage(
      retrieved.map((d) => database[d].camToWorld),
      heads,
    );
    expect(e.rays.map((x) => x.distanceToCentre)).toEqual(ref.rays.map((x) => x.distanceToCentre));
    expect(e.conditioning).toBe(r.conditioning);
    expect(e.robust).toBe(false);
  });

  it('robust averaging: the result’s inliers are the ones used, the outlier is named and measured', () => {
    const robust = robustAverageMotion(
      retrieved.map((d) => database[d].camToWorld),
      heads,
    );
    expect(robust.inliers).toEqual([0, 1, 3]);
    const r = result(robust.inliers);
    const e = explainQuery(r, database)!;
    expect(e.robust).toBe(true);
    expect(e.camToWorld).toEqual(r.camToWorld);
    expect(e.rays.filter((x) => !x.inlier).map((x) => e.views[x.view].label)).toEqual(['d4.png']);
    expect(e.rays[2].distanceToCentre).toBeGreaterThan(0.05);
  });

  it('a result from another database (an image index it lacks) has no explanation', () => {
    expect(explainQuery(result(null), database.slice(0, 4))).toBeNull();
  });
});
