import { describe, expect, it } from 'vitest';
import { readPairsFile, writePairsFile } from '../../src/geometry/formats/pairs-file.ts';
import type { Mat4Rows } from '../../src/geometry/mat4.ts';
import { opticalAxisAngleDeg, pairsFromPoses } from '../../src/geometry/pairs-from-poses.ts';

const rad = (deg: number) => (deg * Math.PI) / 180;

/** camToWorld of a camera at `centre`, turned `yawDeg` about the world y axis and then rolled `rollDeg` about its own z. */
function camera(centre: [number, number, number], yawDeg = 0, rollDeg = 0): Mat4Rows {
  const [cy, sy, cr, sr] = [
    Math.cos(rad(yawDeg)),
    Math.sin(rad(yawDeg)),
    Math.cos(rad(rollDeg)),
    Math.sin(rad(rollDeg)),
  ];
  const yaw = [
    [cy, 0, sy],
    [0, 1, 0],
    [-sy, 0, cy],
  ];
  const roll = [
    [cr, -sr, 0],
    [sr, cr, 0],
    [0, 0, 1],
  ];
  const R = yaw.map((row) => [0, 1, 2].map((j) => row.reduce((s, v, k) => s + v * roll[k][j], 0)));
  return [...R.map((row, i) => [...row, centre[i]]), [0, 0, 0, 1]];
}

const query = { name: 'q.jpg', camToWorld: camera([0, 0, 0]) };
// Distances to the query: a 1, b 0.5, c 2, d 3; optical-axis angles: a 0, b 40, c 20, d 0 (rolled 90 degrees).
const database = [
  { name: 'a.jpg', camToWorld: camera([1, 0, 0]) },
  { name: 'b.jpg', camToWorld: camera([0.5, 0, 0], 40) },
  { name: 'c.jpg', camToWorld: camera([2, 0, 0], -20) },
  { name: 'd.jpg', camToWorld: camera([0, 0, 3], 0, 90) },
  { name: 'q.jpg', camToWorld: camera([0, 0, 0]) },
];

describe('pairsFromPoses (hand-made poses)', () => {
  it('measures the angle between optical axes, ignoring roll about the axis', () => {
    expect(opticalAxisAngleDeg(query.camToWorld, database[1].camToWorld)).toBeCloseTo(40, 10);
    expect(opticalAxisAngleDeg(query.camToWorld, database[2].camToWorld)).toBeCloseTo(20, 10);
    expect(opticalAxisAngleDeg(query.camToWorld, database[3].camToWorld)).toBeCloseTo(0, 10);
    expect(opticalAxisAngleDeg(camera([0, 0, 0], 180), query.camToWorld)).toBeCloseTo(180, 10);
  });

  it('nearest centres first among the images within 30 degrees; the query itself and b (40 degrees) are left out', () => {
    expect(pairsFromPoses([query], database, { top: 3 })).toEqual([
      { query: 'q.jpg', database: ['a.jpg', 'c.jpg', 'd.jpg'] },
    ]);
    expect(pairsFromPoses([query], database, { top: 1 })[0].database).toEqual(['a.jpg']);
  });

  it('a wider angle limit lets b in, nearest of all; a narrower one keeps only the aligned axes', () => {
    expect(pairsFromPoses([query], database, { top: 2, maxAngleDeg: 45 })[0].database).toEqual(['b.jpg', 'a.jpg']);
    expect(pairsFromPoses([query], database, { top: 5, maxAngleDeg: 10 })[0].database).toEqual(['a.jpg', 'd.jpg']);
  });

  it('fewer images inside the angle than top: a shorter list, or an empty one', () => {
    const behind = { name: 'back.jpg', camToWorld: camera([0, 0, -1], 180) };
    expect(pairsFromPoses([behind], database, { top: 4 })).toEqual([{ query: 'back.jpg', database: [] }]);
  });

  it('equal distances keep the database order', () => {
    const twins = [
      { name: 'x.jpg', camToWorld: camera([0, 1, 0]) },
      { name: 'w.jpg', camToWorld: camera([0, -1, 0]) },
    ];
    expect(pairsFromPoses([query], twins, { top: 2 })[0].database).toEqual(['x.jpg', 'w.jpg']);
  });

  it('one list per query, in query order, that round-trips through the common pairs format', () => {
    const queries = [query, { name: 'a.jpg', camToWorld: database[0].camToWorld }];
    const pairs = pairsFromPoses(queries, database, { top: 2 });
    // For a.jpg, c.jpg (index 2) and q.jpg (index 4) are both 1 away: database order breaks the tie.
    expect(pairs.map((p) => p.query)).toEqual(['q.jpg', 'a.jpg']);
    expect(pairs[1].database).toEqual(['c.jpg', 'q.jpg']);
    expect(readPairsFile(writePairsFile(pairs))).toEqual(pairs);
  });

  it('refuses a top below 1 and an angle outside 0..180', () => {
    expect(() => pairsFromPoses([query], database, { top: 0 })).toThrow(/top must be a positive integer/);
    expect(() => pairsFromPoses([query], database, { top: 2, maxAngleDeg: 200 })).toThrow(/0\.\.180/);
  });
});
