import { describe, expect, it } from 'vitest';
import { roundHalfEven } from '../../src/common/round-half-even.ts';

describe('roundHalfEven (Python round, np.round, cvRound)', () => {
  it('rounds ties to the even neighbour, on both sides of zero', () => {
    expect([0.5, 1.5, 2.5, 3.5, -0.5, -1.5, -2.5].map(roundHalfEven)).toEqual([0, 2, 2, 4, 0, -2, -2]);
  });

  it('rounds everything else to the nearest integer', () => {
    expect([2.4999, 2.5001, -2.4999, -2.5001, 7, 1023.75].map(roundHalfEven)).toEqual([2, 3, -2, -3, 7, 1024]);
  });
});
