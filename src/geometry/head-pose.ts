/**
 * Pose-head outputs -> 4x4 transforms (spec §1.8, §1.9).
 *
 * The network has one pose head, applied to each view's decoder tokens:
 * - the **view-2 head** (reference `pose2`, "pose2to1") gives `T_1from2`: X_cam1 = R X_cam2 + t, i.e. camera 2's
 *   camera-to-world pose with the world taken as camera 1; t is camera 2's centre in camera-1 coordinates;
 * - the **view-1 head** (reference `pose1`) gives `T_2from1`.
 * The two are predicted independently and are not exact inverses (see pose-summary's headDisagreementDeg).
 * OpenCV camera axes. Translation is up to scale: it is kept exactly as the network outputs it, and any
 * normalisation (pose-summary's normalizeTranslation) is a display choice.
 */
import { rigidFromRt, type Mat4Rows } from './mat4.ts';
import { rotationFrom9D } from './rotation-9d.ts';

/** [R(rot9) | t] with last row 0 0 0 1. Pass the view-2 head to get T_1from2, the view-1 head to get T_2from1. */
export function transformFromHead(rot9: ArrayLike<number>, t: ArrayLike<number>): Mat4Rows {
  if (t.length !== 3) throw new Error(`transformFromHead: expected 3 translation values, got ${t.length}`);
  return rigidFromRt(rotationFrom9D(rot9), t);
}
