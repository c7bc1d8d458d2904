/** explainFrame on a run's plain results: database roles, centres and the overlay data drawn from them. */
import { describe, expect, it } from 'vitest';
import { averageMotion } from '../../../../src/geometry/motion-averaging.ts';
import { identity4, invertRigid, multiply4, rigidFromRt, translationOf } from '../../../../src/geometry/mat4.ts';
import type { FrameLocalization } from '../../../../src/worker/protocol.ts';
import { DATABASE_COLORS, explainFrame } from '../../../../web/video/explain/frame-explanation.ts';
import { motionOverlayData } from '../../../../web/motion-explain/view-explanation.ts';

const rotY = (deg: number) => {
  const a = (deg * Math.PI) / 180;
  return [
    [Math.cos(a), 0, Math.sin(a)],
    [0, 1, 0],
    [-Math.sin(a), 0, Math.cos(a)],
  ];
};
const timings = { load: 0, encode: 0, decode: 0, average: 0, total: 0 };

function frame(
  index: number,
  role: FrameLocalization['role'],
  camToWorld: number[][],
  database: number[],
  T: number[][][],
): FrameLocalization {
  return {
    index,
    name: `f${index}`,
    role,
    camToWorld,
    degenerate: false,
    conditioning: null,
    maxRayAngleDeg: null,
    database,
    T_dbFromQuery: T,
    timingsMs: timings,
  };
}

describe('explainFrame', () => {
  const A = identity4();
  const B = rigidFromRt(rotY(-10), [1, 0, 0.1]);
  const truth = [rigidFromRt(rotY(5), [0.3, 0, 1.2]), rigidFromRt(rotY(8), [0.6, 0.05, 1.4])];
  // Sequential mode: frame 2 uses A, B and frame 1 (its result) as database views; translations rescaled.
  const rel = (db: number[][], q: number[][], s: number) =>
    multiply4(invertRigid(db), q).map((row, r) => row.map((v, c) => (c === 3 && r < 3 ? v * s : v)));
  const q1 = averageMotion([A, B], [rel(A, truth[0], 0.7), rel(B, truth[0], 1.9)]).camToWorld;
  const q2T = [rel(A, truth[1], 0.4), rel(B, truth[1], 1.1), rel(q1, truth[1], 3)];
  const q2 = averageMotion([A, B, q1], q2T).camToWorld;
  const results: FrameLocalization[] = [
    frame(0, 'keyframe-a', A, [], []),
    frame(1, 'query', q1, [0, 3], [rel(A, truth[0], 0.7), rel(B, truth[0], 1.9)]),
    frame(2, 'query', q2, [0, 3, 1], q2T),
    frame(3, 'keyframe-b', B, [0], [B]),
  ];

  it('explains a query from its database frames; the centre is the frame’s own result', () => {
    const e = explainFrame(results, [0, 3], 2)!;
    expect(e.database).toEqual([
      { position: 0, role: 'keyframe A' },
      { position: 3, role: 'keyframe B' },
      { position: 1, role: 'previous frame' },
    ]);
    e.centre.forEach((x, k) => expect(x).toBeCloseTo(translationOf(q2)[k], 12));
    e.centre.forEach((x, k) => expect(x).toBeCloseTo(translationOf(truth[1])[k], 9));
    expect(e.rays.map((r) => r.origin)).toEqual([translationOf(A), translationOf(B), translationOf(q1)]);
  });

  it('keyframes and frames whose database results are missing have no explanation', () => {
    expect(explainFrame(results, [0, 3], 0)).toBeNull();
    expect(explainFrame(results, [0, 3], 3)).toBeNull();
    expect(explainFrame([results[0], results[1], results[2], null], [0, 3], 2)).toBeNull();
  });

  it('overlay data: one coloured ray per database view, candidate axes as long as a frustum', () => {
    const e = explainFrame(results, [0, 3], 2)!;
    const o = motionOverlayData(e, 0.12);
    expect(o.rays.map((r) => r.color)).toEqual([
      DATABASE_COLORS['keyframe A'],
      DATABASE_COLORS['keyframe B'],
      DATABASE_COLORS['previous frame'],
    ]);
    expect(o.rays.map((r) => r.direction)).toEqual(e.rays.map((r) => r.direction));
    expect(o.axesLength).toBe(0.12);
    expect(o.rotationCandidates).toHaveLength(3);
  });
});
