/** The map mode's state: plain data (the scene and the tables render from it; a setting change never re-runs). */
import type { PosedDatabaseFormat } from '../../src/database/posed-database.ts';
import type { Mat4Rows } from '../../src/geometry/mat4.ts';
import type { LocalizedQueryData, VislocSummary } from '../../src/worker/protocol.ts';
import type { ModeRun } from '../shell/mode-run.ts';

export interface MapDatabase {
  name: string;
  format: PosedDatabaseFormat;
  images: { name: string; camToWorld: Mat4Rows }[];
  notes: string[];
  /** Content key for the worker's in-memory tokens: names, sizes and modification times of the image files. */
  key: string;
}

export interface MapQueryItem {
  name: string;
  width: number;
  height: number;
}

export type MapRun = ModeRun;

export interface MapModeState {
  database: MapDatabase | null;
  queries: MapQueryItem[];
  retrieval: 'tokens' | 'all';
  /** K of built-in retrieval (text as typed; checked on Run). */
  top: string;
  robust: boolean;
  loading: string | null;
  run: MapRun | null;
  /** One slot per query of the last run, filled as results arrive. */
  results: (LocalizedQueryData | null)[];
  /** The database and queries the results belong to. */
  resultsFor: { database: MapDatabase; queries: MapQueryItem[] } | null;
  outcome: { status: 'done' | 'cancelled' | 'failed'; summary: VislocSummary | null } | null;
  frustumScale: number;
  /** The query whose motion averaging is explained (index into the results). */
  selected: number | null;
  /** Draw the selected query's rays, centre and rotation candidates in the map. */
  showRays: boolean;
}

export function initialMapState(): MapModeState {
  return {
    database: null,
    queries: [],
    retrieval: 'tokens',
    top: '5',
    robust: false,
    loading: null,
    run: null,
    results: [],
    resultsFor: null,
    outcome: null,
    frustumScale: 0.1,
    selected: null,
    showRays: true,
  };
}

/** The localized query `step` places after `from` (-1: before), in index order; `from` null starts at an end. */
export function steppedQuery(results: MapModeState['results'], from: number | null, step: 1 | -1): number | null {
  const done = results.flatMap((r, i) => (r ? [i] : []));
  if (done.length === 0) return null;
  if (from === null) return step > 0 ? done[0] : done[done.length - 1];
  const next = step > 0 ? done.find((i) => i > from) : [...done].reverse().find((i) => i < from);
  return next ?? from;
}

/** K for built-in retrieval, or a message saying what is wrong. */
export function parseTop(text: string, databaseSize: number): { top: number } | { error: string } {
  const k = Number(text);
  if (!/^\s*\d+\s*$/.test(text) || !(k >= 1))
    return { error: `K (images to retrieve) must be a whole number ≥ 1, got “${text}”` };
  if (databaseSize > 0 && k > databaseSize)
    return { error: `K = ${k} is more than the ${databaseSize} database images` };
  return { top: k };
}
