/**
 * Scores of visual localization against a posed database, as the paper reports them (reference
 * eval_visloc.py): per query the centre error |c - c_gt| (data-set units: metres) and the rotation error
 * (degrees); per scene the medians and the share of queries within (distance, angle) thresholds.
 * Also the GT "view overlap proxy" of a retrieved database image: its rotation angle and centre distance to the
 * query, so a user can judge whether a retrieval is sensible, and the recall of a retrieval against a reference
 * list (e.g. one made from GT poses).
 */
import { norm3, sub3 } from '../geometry/mat3.ts';
import { translationOf, type Mat4Rows } from '../geometry/mat4.ts';
import { rotationErrorDeg } from '../geometry/metrics.ts';
import { median } from '../geometry/statistics.ts';

/** (metres, degrees): 7 Scenes' (5 cm, 5°) and the long-term localization benchmark's three bands. */
export const VISLOC_THRESHOLDS: readonly (readonly [number, number])[] = [
  [0.05, 5],
  [0.25, 2],
  [0.5, 5],
  [5, 10],
];

export interface PoseError {
  t_m: number;
  r_deg: number;
}

export function poseError(camToWorld: Mat4Rows, gtCamToWorld: Mat4Rows): PoseError {
  return {
    t_m: norm3(sub3(translationOf(camToWorld), translationOf(gtCamToWorld))),
    r_deg: rotationErrorDeg(camToWorld, gtCamToWorld),
  };
}

export interface VislocSummary {
  queries: number;
  median: PoseError;
  /** Share (0..1) of queries within each threshold, keyed "0.25m,2deg". */
  within: Record<string, number>;
  degenerate: number;
}

export const thresholdKey = ([m, deg]: readonly [number, number]): string => `${m}m,${deg}deg`;

export function summarizeVisloc(
  errors: readonly (PoseError & { degenerate: boolean })[],
  thresholds: readonly (readonly [number, number])[] = VISLOC_THRESHOLDS,
): VislocSummary {
  const within: Record<string, number> = {};
  for (const th of thresholds) {
    const ok = errors.filter((e) => e.t_m <= th[0] && e.r_deg <= th[1]).length;
    within[thresholdKey(th)] = errors.length === 0 ? Number.NaN : ok / errors.length;
  }
  return {
    queries: errors.length,
    median: { t_m: median(errors.map((e) => e.t_m)), r_deg: median(errors.map((e) => e.r_deg)) },
    within,
    degenerate: errors.filter((e) => e.degenerate).length,
  };
}

/** GT rotation angle (degrees) and centre distance between a database image and the query. */
export function overlapProxy(dbCamToWorld: Mat4Rows, queryGtCamToWorld: Mat4Rows): { rotDeg: number; distM: number } {
  const e = poseError(dbCamToWorld, queryGtCamToWorld);
  return { rotDeg: e.r_deg, distM: e.t_m };
}

/**
 * Share of a reference list's first `k` entries (default: as many as were retrieved) found among the retrieved
 * ones; null when that part of the reference is empty. Entries are database indices.
 */
export function retrievalRecall(
  retrieved: readonly number[],
  reference: readonly number[],
  k = retrieved.length,
): number | null {
  const expected = reference.slice(0, k);
  if (expected.length === 0) return null;
  const got = new Set(retrieved);
  return expected.filter((i) => got.has(i)).length / expected.length;
}
