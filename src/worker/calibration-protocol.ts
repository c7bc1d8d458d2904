/**
 * Messages between the page and a throwaway calibration worker (calibration.worker.ts). ORT fixes its WASM thread
 * count once per instance, so each candidate count gets a worker of its own, which is then terminated.
 */
import type { ThreadTiming } from './thread-choice.ts';

export interface CalibrationRequest {
  type: 'calibrate';
  threads: number;
  /** Untimed passes first, then timed passes alternating fp32 and int8 (median of each). */
  warmup: number;
  runs: number;
}

export type CalibrationEvent =
  | { type: 'status'; message: string }
  | {
      type: 'measured';
      timing: ThreadTiming;
      /** ort.env.versions.web of the worker's ORT. */
      ortVersion: string;
      /** SharedArrayBuffer exists in the worker (it is cross-origin isolated): ORT's threads need it. */
      sharedArrayBuffer: boolean;
    }
  | { type: 'error'; message: string };
