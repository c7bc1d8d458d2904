import { describe, expect, it } from 'vitest';
import type { VislocSummary } from '../../../src/worker/protocol.ts';
import { tokenCacheLine } from '../../../web/map/token-cache-line.ts';

const summary = (patch: Partial<VislocSummary>): VislocSummary => ({
  queries: 3,
  databaseImages: 8,
  databaseEncoded: 0,
  databaseEncodeMs: 0,
  tokenCache: null,
  resolution: 224,
  backend: 'wasm',
  dtype: 'fp32',
  model: 'small',
  elapsedMs: 1,
  ...patch,
});

describe('map mode token cache line', () => {
  it('says how many images came from the token cache, its size in MiB and where; the rest encoded or in memory', () => {
    const cached = { location: 'opfs', fromCache: 8, stored: 0, bytes: 4_823_449, warning: null };
    expect(tokenCacheLine(summary({ tokenCache: cached }))).toBe(
      '8 database images from the token cache (4.6 MiB, OPFS) · 0 database images encoded by this run.',
    );
    const mixed = { ...cached, fromCache: 5, stored: 1 };
    expect(tokenCacheLine(summary({ databaseEncoded: 1, tokenCache: mixed }))).toBe(
      '5 database images from the token cache (4.6 MiB, OPFS) · 1 database image encoded by this run · 2 database images still in the worker’s memory.',
    );
  });

  it('a store that failed says so, with its reason', () => {
    const failed = { location: 'memory', fromCache: 0, stored: 0, bytes: 0, warning: 'storage full' };
    expect(tokenCacheLine(summary({ databaseEncoded: 8, tokenCache: failed }))).toBe(
      '8 database images encoded by this run; not saved to a token cache (storage full).',
    );
  });
});
