/**
 * The motion-averaging explanation of one localized query of the map mode, from its plain result: its raw heads
 * (T_dbFromQuery, one per database image it used, in retrieval order) against those images' given poses, with
 * the robust inliers when robust averaging ran; the database views are named by their image names, tagged and
 * coloured by retrieval rank (#1 = most similar). The same inputs the worker averaged, so the centre shown is the query's own.
 */
import type { Mat4Rows } from '../../../src/geometry/mat4.ts';
import type { LocalizedQueryData } from '../../../src/worker/protocol.ts';
import { explainViews, paletteColor, type ViewsExplanation } from '../../motion-explain/view-explanation.ts';

/** null when the result does not belong to this database (an image it used is missing). */
export function explainQuery(
  result: LocalizedQueryData,
  database: readonly { name: string; camToWorld: Mat4Rows }[],
): ViewsExplanation | null {
  const used = result.retrieved.map((r) => database[r.index]);
  if (used.length === 0 || used.some((d) => d === undefined) || used.length !== result.T_dbFromQuery.length) {
    return null;
  }
  return explainViews(
    used.map((d, k) => ({ label: d.name, color: paletteColor(k), tag: `#${k + 1}` })),
    used.map((d) => d.camToWorld),
    result.T_dbFromQuery,
    result.inliers,
  );
}
