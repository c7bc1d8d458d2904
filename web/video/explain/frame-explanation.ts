/**
 * The motion-averaging explanation of one localized frame, from the run's plain results: the frame's raw heads
 * (T_dbFromQuery) against the camToWorld its database frames ended up with, through the shared explainViews
 * (web/motion-explain): the same inputs the pipeline averaged, so the centre shown is the frame's own. The
 * database views are named by their role: keyframe A, keyframe B or the previous frame.
 */
import type { FrameLocalization } from '../../../src/worker/protocol.ts';
import { explainViews, type ViewsExplanation } from '../../motion-explain/view-explanation.ts';

export type DatabaseRole = 'keyframe A' | 'keyframe B' | 'previous frame';

export interface FrameExplanation extends ViewsExplanation {
  /** Position of the explained frame. */
  position: number;
  /** Per database view, in the explanation's order: its position and what it is. */
  database: { position: number; role: DatabaseRole }[];
}

/** Colours of the database views' rays and candidates: A orange (the keyframe colour), B blue, previous violet. */
export const DATABASE_COLORS: Record<DatabaseRole, number> = {
  'keyframe A': 0xff9f1a,
  'keyframe B': 0x5ac8fa,
  'previous frame': 0xbf5af2,
};

/** null for keyframes, frames without a result, or when a database frame's result is missing. */
export function explainFrame(
  results: ReadonlyArray<FrameLocalization | null>,
  keyframes: readonly [number, number],
  position: number,
): FrameExplanation | null {
  const frame = results[position];
  if (!frame || frame.role !== 'query' || frame.database.length === 0) return null;
  const dbPoses = frame.database.map((p) => results[p]?.camToWorld ?? null);
  if (dbPoses.some((p) => p === null) || dbPoses.length !== frame.T_dbFromQuery.length) return null;
  const database = frame.database.map((p) => ({
    position: p,
    role: (p === keyframes[0] ? 'keyframe A' : p === keyframes[1] ? 'keyframe B' : 'previous frame') as DatabaseRole,
  }));
  const views = database.map((d) => ({ label: `${d.role} (#${d.position})`, color: DATABASE_COLORS[d.role] }));
  const explanation = explainViews(views, dbPoses as NonNullable<(typeof dbPoses)[number]>[], frame.T_dbFromQuery);
  return { ...explanation, position, database };
}
