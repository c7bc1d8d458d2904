import { describe, expect, it } from 'vitest';
import { memorySessionOptions } from '../../../src/model/runtime/session-memory.ts';

describe('memorySessionOptions', () => {
  it("leaves the runtime's defaults alone when nothing is asked, at optimisation level 'all'", () => {
    expect(memorySessionOptions()).toEqual({ options: { graphOptimizationLevel: 'all' }, extraSession: {} });
  });

  it('maps each option to its ORT field or session config entry', () => {
    expect(
      memorySessionOptions({ prepacking: false, cpuArena: true, memPattern: false, optimization: 'basic' }),
    ).toEqual({
      options: { graphOptimizationLevel: 'basic', enableCpuMemArena: true, enableMemPattern: false },
      extraSession: { disable_prepacking: '1' },
    });
    expect(memorySessionOptions({ prepacking: true }).extraSession).toEqual({});
  });
});
