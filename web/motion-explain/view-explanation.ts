/**
 * The motion-averaging explanation of one localized camera, shared by the video mode (database views are
 * keyframes A/B and the previous frame) and the map mode (database images by name): src/geometry's
 * explainMotionAverage on the same inputs the pipeline averaged (robust: on its inliers), plus what each
 * database view is called and its colour, and the same data as the 3D views draw it.
 */
import type { Mat4Rows } from '../../src/geometry/mat4.ts';
import { explainMotionAverage, type MotionExplanation } from '../../src/geometry/motion-diagnostics.ts';
import type { MotionOverlayData } from '../../src/viewer/index.ts';

export interface ExplainedView {
  /** What the database view is, as the tables name it (e.g. "keyframe A (#0)", a database image's file name). */
  label: string;
  /** Colour of its ray, rotation candidate and swatch. */
  color: number;
  /** A short name for the columns of the angle table when labels are long (e.g. the retrieval rank "#2"). */
  tag?: string;
}

export interface ViewsExplanation extends MotionExplanation {
  /** One per database view, in the order of the inputs (rays refer to them by `view`). */
  views: ExplainedView[];
  /** Whether robust inlier selection ran (the inliers column is shown then). */
  robust: boolean;
}

/** Ray colours by position when the views have no role of their own (the map's retrieved images, best first). */
export const VIEW_PALETTE = [
  0xff9f1a, 0x5ac8fa, 0xbf5af2, 0x64d2ff, 0xff375f, 0x30d158, 0xffd60a, 0xac8e68, 0x0a84ff, 0xff6482,
] as const;

export const paletteColor = (position: number): number => VIEW_PALETTE[position % VIEW_PALETTE.length];

export function explainViews(
  views: ExplainedView[],
  dbCamToWorld: Mat4Rows[],
  T_dbFromQuery: Mat4Rows[],
  inliers: readonly number[] | null = null,
): ViewsExplanation {
  if (views.length !== dbCamToWorld.length) {
    throw new Error(`explainViews: ${views.length} views named but ${dbCamToWorld.length} database poses`);
  }
  const explanation = explainMotionAverage(dbCamToWorld, T_dbFromQuery, inliers ? { inliers } : {});
  return { ...explanation, views, robust: inliers !== null };
}

/** The explanation as the 3D views draw it (colours per view, views left out dashed, axes as long as a frustum). */
export function motionOverlayData(e: ViewsExplanation, frustumScale: number): MotionOverlayData {
  return {
    rays: e.rays.map((r) => ({
      origin: r.origin,
      direction: r.direction,
      color: e.views[r.view].color,
      ...(r.inlier ? {} : { outlier: true }),
    })),
    centre: e.centre,
    rotationCandidates: e.rotationCandidates.flatMap((rotation, i) =>
      e.inliers.includes(i) ? [{ rotation, color: e.views[i].color }] : [],
    ),
    axesLength: frustumScale,
  };
}
