/** Number and size formatting for the UI (pure). */
import type { Mat4Rows } from '../../src/geometry/mat4.ts';

/** Binary mebibytes with one decimal ("4.6 MiB"), as the token cache sizes are stated. */
export function formatMiB(bytes: number): string {
  return Number.isFinite(bytes) && bytes >= 0 ? `${(bytes / 1048576).toFixed(1)} MiB` : '–';
}

export function formatBytes(bytes: number): string {
  if (!Number.isFinite(bytes) || bytes < 0) return '–';
  if (bytes < 1000) return `${bytes} B`;
  const units = ['kB', 'MB', 'GB', 'TB'];
  let v = bytes / 1000;
  let i = 0;
  while (v >= 1000 && i < units.length - 1) {
    v /= 1000;
    i++;
  }
  return `${v < 10 ? v.toFixed(2) : v < 100 ? v.toFixed(1) : v.toFixed(0)} ${units[i]}`;
}

export function formatSpeed(bytesPerSecond: number): string {
  return bytesPerSecond > 0 ? `${formatBytes(bytesPerSecond)}/s` : '–';
}

export function formatEta(seconds: number | null): string {
  if (seconds === null || !Number.isFinite(seconds) || seconds < 0) return '–';
  const s = Math.round(seconds);
  if (s < 60) return `${s} s`;
  const m = Math.floor(s / 60);
  if (m < 60) return `${m} min ${String(s % 60).padStart(2, '0')} s`;
  return `${Math.floor(m / 60)} h ${String(m % 60).padStart(2, '0')} min`;
}

/** A duration for a status line: whole milliseconds under a second, else seconds with two decimals. */
export function formatDuration(ms: number): string {
  if (!Number.isFinite(ms)) return '–';
  return ms < 1000 ? `${ms.toFixed(0)} ms` : `${(ms / 1000).toFixed(2)} s`;
}

/** Fixed decimals with a real minus sign and no "-0". */
export function formatFixed(x: number, digits = 4): string {
  if (!Number.isFinite(x)) return String(x);
  const s = x.toFixed(digits);
  return /^-0\.?0*$/.test(s) ? s.slice(1) : s.replace('-', '−');
}

export function formatVector(v: readonly number[], digits = 3): string {
  return `[${v.map((x) => formatFixed(x, digits)).join(', ')}]`;
}

/**
 * A 4x4 as copyable text: one row per line, columns aligned, ASCII minus, full float precision by default
 * (pastes into NumPy as `np.array(...)` when `asArray`).
 */
export function matrixText(T: Mat4Rows, options: { digits?: number; asArray?: boolean } = {}): string {
  const digits = options.digits ?? 8;
  const cells = T.map((row) => row.map((x) => (Object.is(x, -0) ? 0 : x).toFixed(digits)));
  const width = Math.max(...cells.flat().map((c) => c.length));
  if (options.asArray) {
    return `[${cells.map((r) => `[${r.map((c) => c.padStart(width)).join(', ')}]`).join(',\n ')}]`;
  }
  return cells.map((r) => r.map((c) => c.padStart(width)).join('  ')).join('\n');
}
