/**
 * Retrieval lists from GT poses, independent of any image content (the idea of hloc's pairs-from-poses): for each
 * query, the database images whose optical axis is within `maxAngleDeg` of the query's, nearest camera centre
 * first. The angle is between the principal axes (camera z, OpenCV), not the full relative rotation, so two views
 * rolled about the same axis still count as seeing the same scene. A database image with the query's own name is
 * left out; a query with fewer than `top` images inside the angle gets a shorter list (possibly empty).
 */
import type { QueryPairs } from './formats/pairs-file.ts';
import { dot3, norm3, sub3 } from './mat3.ts';
import { translationOf, type Mat4Rows } from './mat4.ts';

export interface NamedPose {
  name: string;
  /** X_world = camToWorld · X_cam, OpenCV camera axes. */
  camToWorld: Mat4Rows;
}

export interface PairsFromPosesOptions {
  /** Database images per query (at most). */
  top: number;
  /** Largest angle between the optical axes, degrees (default 30, as hloc). */
  maxAngleDeg?: number;
}

export const DEFAULT_PAIRS_MAX_ANGLE_DEG = 30;

/** The camera's viewing direction (its z axis) in world coordinates, unit length. */
export function opticalAxis(camToWorld: Mat4Rows): number[] {
  const z = [camToWorld[0][2], camToWorld[1][2], camToWorld[2][2]];
  const n = norm3(z);
  return z.map((v) => v / n);
}

/** Angle in degrees between two cameras' optical axes. */
export function opticalAxisAngleDeg(a: Mat4Rows, b: Mat4Rows): number {
  const c = Math.min(1, Math.max(-1, dot3(opticalAxis(a), opticalAxis(b))));
  return (Math.acos(c) * 180) / Math.PI;
}

export function pairsFromPoses(
  queries: readonly NamedPose[],
  database: readonly NamedPose[],
  options: PairsFromPosesOptions,
): QueryPairs[] {
  const { top } = options;
  const maxAngle = options.maxAngleDeg ?? DEFAULT_PAIRS_MAX_ANGLE_DEG;
  if (!(Number.isInteger(top) && top >= 1))
    throw new Error(`pairs from poses: top must be a positive integer, got ${top}`);
  if (!(maxAngle >= 0 && maxAngle <= 180))
    throw new Error(`pairs from poses: the angle limit must be within 0..180 degrees, got ${maxAngle}`);
  const centres = database.map((d) => translationOf(d.camToWorld));
  return queries.map((q) => {
    const c = translationOf(q.camToWorld);
    const candidates = database.flatMap((d, index) =>
      d.name !== q.name && opticalAxisAngleDeg(q.camToWorld, d.camToWorld) <= maxAngle
        ? [{ index, dist: norm3(sub3(centres[index], c)) }]
        : [],
    );
    candidates.sort((a, b) => a.dist - b.dist || a.index - b.index);
    return { query: q.name, database: candidates.slice(0, top).map((x) => database[x.index].name) };
  });
}
