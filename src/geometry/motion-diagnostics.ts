/**
 * What motion averaging decided and why, as plain data for the localization explainer: the rotation candidates
 * and how far apart they are, each database camera's ray (its centre along its predicted translation direction),
 * the least-squares centre and its perpendicular distance to every ray, and the conditioning next to the
 * degeneracy threshold, with a plain-words reason when the centre is unreliable. Same maths as averageMotion.
 * With `inliers` (the robust variant's choice) the averaging uses those views only, as robustAverageMotion does;
 * every view's candidate and ray is still listed, flagged, and measured against the inliers' centre and median.
 */
import { cross3, norm3, sub3 } from './mat3.ts';
import { rotationOf, translationOf, type Mat3Rows, type Mat4Rows } from './mat4.ts';
import { rotationErrorDeg } from './metrics.ts';
import { averageMotion, DEGENERATE_CONDITIONING, type MotionAverageOptions } from './motion-averaging.ts';

/** Candidates further apart than this (degrees) are worth a note: the network's heads disagree. */
export const ROTATION_DISAGREEMENT_DEG = 5;

export interface MotionRay {
  /** Index of the database view this ray belongs to (a view whose translation is zero has no ray). */
  view: number;
  /** Database camera centre, world frame. */
  origin: number[];
  /** Unit direction in the world frame from the database centre towards the query (its predicted translation). */
  direction: number[];
  /** Perpendicular distance from the least-squares centre to this ray's line, world units. */
  distanceToCentre: number;
  /** Whether the averaging used this view (always, unless robust inlier selection left it out). */
  inlier: boolean;
}

export type DegeneracyReason = 'ok' | 'parallel-rays' | 'too-few-rays' | 'rotation-collapsed';

export interface MotionExplanation {
  /** One per database view, in order: R_db · Q (the query's rotation as each database view predicts it). */
  rotationCandidates: Mat3Rows[];
  /** Angle between candidates i and j, degrees (symmetric, 0 on the diagonal). */
  candidateAnglesDeg: number[][];
  /** Angle from each candidate to the averaged rotation, degrees. */
  candidateToAverageDeg: number[];
  /** Indices of the views the averaging used, ascending (all of them unless robust inlier selection ran). */
  inliers: number[];
  /** Largest angle between two candidates the averaging used, degrees. */
  maxCandidateAngleDeg: number;
  /** maxCandidateAngleDeg > ROTATION_DISAGREEMENT_DEG. */
  rotationsDisagree: boolean;
  rays: MotionRay[];
  /** The query's camToWorld as averageMotion gives it. */
  camToWorld: Mat4Rows;
  centre: number[];
  conditioning: number;
  /** The threshold `conditioning` is compared with. */
  degenerateBelow: number;
  degenerate: boolean;
  reason: DegeneracyReason;
  /** One sentence a student can read. */
  explanation: string;
}

/** Distance from point x to the line through `origin` along unit `direction`. */
export function distanceToLine(x: ArrayLike<number>, origin: ArrayLike<number>, direction: ArrayLike<number>): number {
  return norm3(cross3(sub3(x, origin), direction));
}

function explain(reason: DegeneracyReason, maxRayAngleDeg: number, threshold: number): string {
  const thresholdDeg = ((2 * Math.asin(threshold) * 180) / Math.PI).toFixed(1);
  switch (reason) {
    case 'ok':
      return `The rays cross at up to ${maxRayAngleDeg.toFixed(1)}°, enough to fix the camera centre.`;
    case 'parallel-rays':
      return (
        `The rays are nearly parallel (they cross at ${maxRayAngleDeg.toFixed(1)}°, under ${thresholdDeg}°): ` +
        'the camera moved along the line through the database cameras, so where it sits along that line is not ' +
        'determined and a small direction error moves the centre far.'
      );
    case 'too-few-rays':
      return 'Fewer than two of the database views used gave a direction, so the rays cannot be intersected.';
    case 'rotation-collapsed':
      return 'The rotation candidates cancelled out in the median (opposite quaternion signs); the rotation is unreliable.';
  }
}

export interface ExplainOptions extends MotionAverageOptions {
  /** The views the averaging used (robustAverageMotion's `inliers`); default all. */
  inliers?: readonly number[];
}

function checkedInliers(inliers: readonly number[] | undefined, n: number): number[] {
  if (inliers === undefined) return [...Array(n).keys()];
  const sorted = [...new Set(inliers)].sort((a, b) => a - b);
  if (sorted.length === 0 || sorted.some((i) => !Number.isInteger(i) || i < 0 || i >= n)) {
    throw new Error(
      `explainMotionAverage: inliers must be distinct view indices in [0, ${n}), got [${inliers.join(', ')}]`,
    );
  }
  return sorted;
}

/**
 * Explains averageMotion(dbCamToWorld, T_dbFromQuery) step by step (same inputs and conventions); with
 * options.inliers, averageMotion on those views only (what robustAverageMotion returns).
 */
export function explainMotionAverage(
  dbCamToWorld: Mat4Rows[],
  T_dbFromQuery: Mat4Rows[],
  options: ExplainOptions = {},
): MotionExplanation {
  const all = averageMotion(dbCamToWorld, T_dbFromQuery, options);
  const inliers = checkedInliers(options.inliers, dbCamToWorld.length);
  const isInlier = (i: number): boolean => inliers.includes(i);
  const result =
    inliers.length === dbCamToWorld.length
      ? all
      : averageMotion(
          inliers.map((i) => dbCamToWorld[i]),
          inliers.map((i) => T_dbFromQuery[i]),
          options,
        );
  const degenerateBelow = options.degenerateBelow ?? DEGENERATE_CONDITIONING;
  const rotationCandidates = all.candidates.map((C) => rotationOf(C));
  const candidateAnglesDeg = rotationCandidates.map((Ri) => rotationCandidates.map((Rj) => rotationErrorDeg(Ri, Rj)));
  const averaged = rotationOf(result.camToWorld);
  const maxCandidateAngleDeg = Math.max(0, ...inliers.flatMap((i) => inliers.map((j) => candidateAnglesDeg[i][j])));
  const centre = translationOf(result.camToWorld);
  const rays: MotionRay[] = [];
  all.candidates.forEach((C, i) => {
    const origin = translationOf(dbCamToWorld[i]);
    const v = sub3(translationOf(C), origin);
    const n = norm3(v);
    if (!(n > 0)) return; // a zero translation has no direction (triangulation skips it too)
    const direction = v.map((x) => x / n);
    rays.push({
      view: i,
      origin,
      direction,
      distanceToCentre: distanceToLine(centre, origin, direction),
      inlier: isInlier(i),
    });
  });
  const usedRays = rays.filter((r) => r.inlier).length;
  const collapsed = result.degenerate && result.conditioning >= degenerateBelow && usedRays >= 2;
  const reason: DegeneracyReason =
    usedRays < 2
      ? 'too-few-rays'
      : result.conditioning < degenerateBelow
        ? 'parallel-rays'
        : collapsed
          ? 'rotation-collapsed'
          : 'ok';
  return {
    rotationCandidates,
    candidateAnglesDeg,
    candidateToAverageDeg: rotationCandidates.map((R) => rotationErrorDeg(R, averaged)),
    inliers,
    maxCandidateAngleDeg,
    rotationsDisagree: maxCandidateAngleDeg > ROTATION_DISAGREEMENT_DEG,
    rays,
    camToWorld: result.camToWorld,
    centre,
    conditioning: result.conditioning,
    degenerateBelow,
    degenerate: result.degenerate,
    reason,
    explanation: explain(reason, result.maxRayAngleDeg, degenerateBelow),
  };
}
