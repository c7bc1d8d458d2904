/** What the map mode says about where a run's database tokens came from (pure: the view renders it). */
import type { VislocSummary } from '../../src/worker/protocol.ts';
import { formatMiB } from '../ui/format.ts';

const images = (n: number): string => `${n} database image${n === 1 ? '' : 's'}`;

export function tokenCacheLine(summary: VislocSummary): string {
  const t = summary.tokenCache;
  const encoded = `${images(summary.databaseEncoded)} encoded by this run`;
  if (!t) return `${encoded}; database tokens are kept in the worker’s memory only.`;
  const memory = summary.databaseImages - summary.databaseEncoded - t.fromCache;
  const kept = memory > 0 ? ` · ${images(memory)} still in the worker’s memory` : '';
  if (t.location === 'memory') return `${encoded}${kept}; not saved to a token cache (${t.warning ?? 'no storage'}).`;
  const where = t.location === 'opfs' ? 'OPFS' : t.location;
  return `${images(t.fromCache)} from the token cache (${formatMiB(t.bytes)}, ${where}) · ${encoded}${kept}.`;
}
