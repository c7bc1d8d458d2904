import { describe, expect, it } from 'vitest';
import { retrievalRecall } from '../../src/eval/visloc.ts';

describe('retrievalRecall', () => {
  it("the share of the reference's first K (K = the number retrieved) that was retrieved, in any order", () => {
    expect(retrievalRecall([3, 1], [1, 3, 7])).toBe(1);
    expect(retrievalRecall([3, 9], [1, 3, 7])).toBe(0.5);
    expect(retrievalRecall([7, 9], [1, 3, 7])).toBe(0); // 7 is the reference's third, outside its first 2
    expect(retrievalRecall([1, 2, 3, 4], [4, 5])).toBe(0.5); // a reference shorter than K: its whole list
  });

  it('an explicit K, and null when the reference has nothing to find', () => {
    expect(retrievalRecall([7, 9], [1, 3, 7], 3)).toBeCloseTo(1 / 3, 15);
    expect(retrievalRecall([1, 2], [])).toBeNull();
  });
});
