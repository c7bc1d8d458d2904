/**
 * Visual-localization results as the project's pose files (src/geometry/formats writers), one way for the CLI
 * (`reloc3r visloc --poses-json/--tum/--colmap`) and the app's map mode: the poses JSON holds the database
 * (keyframe: true, its given poses) then the queries (degenerate, conditioning), and a `localization` block with
 * each query's averaging inputs (the database images used, in retrieval order, their raw heads T_dbFromQuery and
 * the robust inliers), from which src/geometry's averageMotion / explainMotionAverage give the query's pose again;
 * TUM and COLMAP hold the queries only (the database is the input). TUM timestamps: a numeric file name, else the
 * query's position.
 */
import { nominalPinholeModel, writeColmapText, type ColmapText } from '../geometry/formats/colmap.ts';
import { writePosesJson } from '../geometry/formats/poses-json.ts';
import { imageTimestamp, writeTum } from '../geometry/formats/tum.ts';
import type { Mat4Rows } from '../geometry/mat4.ts';

export interface ExportedQuery {
  index: number;
  name: string;
  camToWorld: Mat4Rows;
  degenerate: boolean;
  conditioning: number;
  /** The averaging's inputs (LocalizedQuery has them): database images used, raw heads, robust inliers. */
  retrieved?: readonly { index: number; name: string }[];
  T_dbFromQuery?: readonly Mat4Rows[];
  inliers?: readonly number[] | null;
}

/** Per query, what its motion averaging used (written only for queries that carry it). */
function localizationBlock(queries: readonly ExportedQuery[]) {
  return {
    queries: queries.flatMap((q) =>
      q.retrieved && q.T_dbFromQuery
        ? [
            {
              index: q.index,
              name: q.name,
              database: q.retrieved.map((d) => d.name),
              databaseIndex: q.retrieved.map((d) => d.index),
              T_dbFromQuery: q.T_dbFromQuery,
              inliers: q.inliers ?? null,
            },
          ]
        : [],
    ),
    convention:
      'T_dbFromQuery[k]: X_db = T X_query for database image database[k] (the view-2 head, translation up to ' +
      'scale); inliers: positions in database kept by robust averaging, null without it',
  };
}

export function vislocPosesJson(
  database: readonly { name: string; camToWorld: Mat4Rows }[],
  queries: readonly ExportedQuery[],
): string {
  const poses = writePosesJson({
    frames: [
      ...database.map((d) => ({ name: d.name, camToWorld: d.camToWorld, keyframe: true })),
      ...queries.map((q) => ({
        name: q.name,
        camToWorld: q.camToWorld,
        keyframe: false,
        degenerate: q.degenerate,
        conditioning: q.conditioning,
      })),
    ],
  });
  if (!queries.some((q) => q.retrieved && q.T_dbFromQuery)) return poses;
  const doc = { ...(JSON.parse(poses) as Record<string, unknown>), localization: localizationBlock(queries) };
  return `${JSON.stringify(doc, null, 1)}\n`;
}

export function vislocTum(queries: readonly ExportedQuery[], databaseName: string): string {
  return writeTum(
    queries.map((q) => ({ timestamp: imageTimestamp(q.name, q.index), camToWorld: q.camToWorld })),
    {
      header: `timestamp tx ty tz qx qy qz qw (camera-to-world, OpenCV axes, world = database ${databaseName}) — reloc3r visloc`,
    },
  );
}

/** Queries as a COLMAP text model with nominal intrinsics; `size` gives each query image's [width, height]. */
export function vislocColmap(
  queries: readonly ExportedQuery[],
  size: (q: ExportedQuery) => [number, number],
): ColmapText {
  return writeColmapText(
    nominalPinholeModel(
      queries.map((q) => {
        const [width, height] = size(q);
        return { name: q.name.replace(/\s/g, '_'), width, height, camToWorld: q.camToWorld };
      }),
    ),
  );
}
