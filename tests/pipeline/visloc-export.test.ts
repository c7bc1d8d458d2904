/** vislocPosesJson: the poses file plus each query's averaging inputs, from which the pose is recomputed. */
import { describe, expect, it } from 'vitest';
import { readPosesJson } from '../../src/geometry/formats/poses-json.ts';
import { rigidFromRt, type Mat4Rows } from '../../src/geometry/mat4.ts';
import { averageMotion } from '../../src/geometry/motion-averaging.ts';
import { robustAverageMotion } from '../../src/geometry/robust-motion-averaging.ts';
import { vislocPosesJson } from '../../src/pipeline/visloc-export.ts';
import { exactHead, rotY } from '../support/synthetic-poses.ts';

const database = [
  { name: 'a.jpg', camToWorld: rigidFromRt(rotY(0), [0, 0, 0]) },
  { name: 'b.jpg', camToWorld: rigidFromRt(rotY(-20), [1, 0, 0]) },
  { name: 'c.jpg', camToWorld: rigidFromRt(rotY(10), [-1, 0.3, 0.4]) },
];
const truth = rigidFromRt(rotY(7), [0.2, 0.1, 1.5]);
const heads: Mat4Rows[] = [2, 0, 1].map((d, k) => exactHead(database[d].camToWorld, truth, k + 0.5));
heads[2][0][3] += 0.05; // one direction a little off: the rays do not meet exactly

describe('vislocPosesJson', () => {
  it('writes each query’s database images, raw heads and inliers; averaging them gives the pose again', () => {
    const poses = [2, 0, 1].map((d) => database[d].camToWorld);
    const plain = averageMotion(poses, heads);
    const robust = robustAverageMotion(poses, heads);
    const queries = [
      { index: 0, name: 'q0.jpg', ...plain, inliers: null },
      { index: 1, name: 'q1.jpg', ...robust, inliers: robust.inliers },
    ].map((q) => ({
      ...q,
      retrieved: [2, 0, 1].map((d) => ({ index: d, name: database[d].name })),
      T_dbFromQuery: heads,
    }));
    const text = vislocPosesJson(database, queries);
    expect(readPosesJson(text).frames.map((f) => f.name)).toEqual(['a.jpg', 'b.jpg', 'c.jpg', 'q0.jpg', 'q1.jpg']);
    const doc = JSON.parse(text) as {
      frames: { name: string; camToWorld: Mat4Rows }[];
      localization: {
        queries: {
          name: string;
          database: string[];
          databaseIndex: number[];
          T_dbFromQuery: Mat4Rows[];
          inliers: number[] | null;
        }[];
      };
    };
    const [q0, q1] = doc.localization.queries;
    expect(q0.database).toEqual(['c.jpg', 'a.jpg', 'b.jpg']);
    expect(q0.databaseIndex).toEqual([2, 0, 1]);
    expect(q0.inliers).toBeNull();
    expect(q1.inliers).toEqual(robust.inliers);
    const dbPose = (name: string) => doc.frames.find((f) => f.name === name)!.camToWorld;
    expect(averageMotion(q0.database.map(dbPose), q0.T_dbFromQuery).camToWorld).toEqual(doc.frames[3].camToWorld);
    const kept = q1.inliers!;
    expect(
      averageMotion(
        kept.map((k) => dbPose(q1.database[k])),
        kept.map((k) => q1.T_dbFromQuery[k]),
      ).camToWorld,
    ).toEqual(doc.frames[4].camToWorld);
  });

  it('queries without their averaging inputs give the plain poses file', () => {
    const text = vislocPosesJson(database, [
      { index: 0, name: 'q.jpg', camToWorld: truth, degenerate: false, conditioning: 0.3 },
    ]);
    expect(JSON.parse(text)).not.toHaveProperty('localization');
  });
});
