import { describe, expect, it } from 'vitest';
import { parseTop, steppedQuery } from '../../../web/map/state.ts';
import { modeFromHash } from '../../../web/shell/mode-tabs.ts';

describe('map mode inputs', () => {
  it('K must be a whole number from 1 to the database size', () => {
    expect(parseTop('5', 8)).toEqual({ top: 5 });
    expect(parseTop(' 8 ', 8)).toEqual({ top: 8 });
    expect(parseTop('9', 8)).toEqual({ error: 'K = 9 is more than the 8 database images' });
    for (const bad of ['0', '2.5', '', 'ten', '-1']) expect(parseTop(bad, 8)).toHaveProperty('error');
  });

  it('#map opens the map mode; anything else but #video the pair mode', () => {
    expect(modeFromHash('#map')).toBe('map');
    expect(modeFromHash('#video')).toBe('video');
    expect(modeFromHash('#maps')).toBe('pair');
    expect(modeFromHash('')).toBe('pair');
  });

  it('arrow-key stepping visits the localized queries only and stops at the ends', () => {
    const r = { name: 'q' } as never;
    const results = [null, r, null, r, r];
    expect(steppedQuery(results, null, 1)).toBe(1);
    expect(steppedQuery(results, null, -1)).toBe(4);
    expect(steppedQuery(results, 1, 1)).toBe(3);
    expect(steppedQuery(results, 3, -1)).toBe(1);
    expect(steppedQuery(results, 4, 1)).toBe(4);
    expect(steppedQuery(results, 1, -1)).toBe(1);
    expect(steppedQuery([null, null], null, 1)).toBeNull();
  });
});
