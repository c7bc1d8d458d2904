/** SessionMemoryOptions as the onnxruntime-common SessionOptions fields both runtimes take. */
import type { InferenceSession } from 'onnxruntime-common';
import type { SessionMemoryOptions } from './types.ts';

/** The fields to spread into SessionOptions; `extraSession` goes under `extra.session` (config entries). */
export function memorySessionOptions(memory: SessionMemoryOptions = {}): {
  options: Pick<InferenceSession.SessionOptions, 'graphOptimizationLevel' | 'enableCpuMemArena' | 'enableMemPattern'>;
  extraSession: Record<string, string>;
} {
  const options: ReturnType<typeof memorySessionOptions>['options'] = {
    graphOptimizationLevel: memory.optimization ?? 'all',
  };
  if (memory.cpuArena !== undefined) options.enableCpuMemArena = memory.cpuArena;
  if (memory.memPattern !== undefined) options.enableMemPattern = memory.memPattern;
  const extraSession: Record<string, string> = {};
  if (memory.prepacking === false) extraSession.disable_prepacking = '1';
  return { options, extraSession };
}
