/**
 * The life of a mode's run that is one worker request (video `localize`, map `visloc`): which events are the
 * mode's, the run record from Run to the end (queued, running with the worker's stage text, cancelling), and the
 * messages every mode gives for the same situation (the pair mode, whose runs queue several at a time, uses the
 * ownership, the texts and the model check). Plain functions on plain data; the controllers keep the store.
 */
import type { WorkerEvent } from '../../src/worker/protocol.ts';
import type { AppState } from './state.ts';

export interface ModeRun {
  requestId: number;
  status: 'queued' | 'running' | 'cancelling';
  stageText: string;
  done: number;
  total: number;
}

export const NO_MODEL_TEXT = 'Load a model first (Model, above).';
export const CANCELLING_TEXT = 'Cancelling…';

/** What a run just sent is waiting for. */
export function startText(app: AppState): string {
  return app.model.loading ? 'Waiting for the model to load…' : 'Starting…';
}

/** What a run the worker queued is waiting for: the model load, or another job. */
export function queuedText(app: AppState): string {
  return app.model.loading ? 'Waiting for the model to load…' : 'Queued behind another job…';
}

/** Every request a mode sent: their late events are that mode's, never another mode's or the shell's. */
export class OwnRequests {
  private readonly ids = new Set<number>();

  add(requestId: number): void {
    this.ids.add(requestId);
  }

  /** The event's request id when it answers one of these requests, else null. */
  requestOf(event: WorkerEvent): number | null {
    if (!('requestId' in event) || event.requestId === null) return null;
    return this.ids.has(event.requestId) ? event.requestId : null;
  }
}

/** Why Run cannot start for want of a model, or null when one is loaded or loading (a run then waits for it). */
export function missingModel(app: AppState): string | null {
  return !app.model.loaded && !app.model.loading ? NO_MODEL_TEXT : null;
}

/** The record of a run just sent. */
export function startedRun(requestId: number, total: number, app: AppState): ModeRun {
  return { requestId, status: 'queued', stageText: startText(app), done: 0, total };
}

/** The worker queued the request: behind the model load, or behind another job. */
export function queuedRun<R extends ModeRun>(run: R, app: AppState): R {
  return { ...run, stageText: queuedText(app) };
}

/** A worker progress message; a run being cancelled keeps saying so. */
export function progressedRun<R extends ModeRun>(run: R, message: string): R {
  return run.status === 'cancelling' ? run : { ...run, status: 'running', stageText: message };
}

/** A result arrived: `text` says which, `patch` the counts; a run being cancelled keeps saying so. */
export function advancedRun<R extends ModeRun>(run: R, text: string, patch: Partial<R>): R {
  const cancelling = run.status === 'cancelling';
  return {
    ...run,
    ...patch,
    status: cancelling ? 'cancelling' : 'running',
    stageText: cancelling ? CANCELLING_TEXT : text,
  };
}

/** Asks the worker to cancel; the run's new record, or null when there is none or it is already cancelling. */
export function cancelledRun<R extends ModeRun>(run: R | null, cancel: (requestId: number) => void): R | null {
  if (!run || run.status === 'cancelling') return null;
  cancel(run.requestId);
  return { ...run, status: 'cancelling', stageText: CANCELLING_TEXT };
}
