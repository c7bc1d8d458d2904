/** web/shell/mode-run.ts: the run record of a one-request mode run, from Run to cancel, and whose events are whose. */
import { describe, expect, it } from 'vitest';
import { parseSettings } from '../../../web/shell/settings.ts';
import { initialState, type AppState } from '../../../web/shell/state.ts';
import {
  advancedRun,
  cancelledRun,
  missingModel,
  NO_MODEL_TEXT,
  OwnRequests,
  progressedRun,
  queuedRun,
  startedRun,
  type ModeRun,
} from '../../../web/shell/mode-run.ts';
import type { LoadedModelInfo, WorkerEvent } from '../../../src/worker/protocol.ts';

const noModel = (): AppState => initialState(parseSettings(null));
const loading = (): AppState => ({
  ...noModel(),
  model: {
    loaded: null,
    loading: { requestId: 1, label: 'm', stage: null, stageText: '', download: null, queued: false },
  },
});
const ready = (): AppState => ({ ...noModel(), model: { loaded: {} as LoadedModelInfo, loading: null } });

describe('mode runs', () => {
  it('Run needs a model loaded or loading', () => {
    expect(missingModel(noModel())).toBe(NO_MODEL_TEXT);
    expect(missingModel(loading())).toBeNull();
    expect(missingModel(ready())).toBeNull();
  });

  it('a run starts queued, says when it waits for the model, then follows the worker', () => {
    expect(startedRun(7, 3, ready())).toEqual({
      requestId: 7,
      status: 'queued',
      stageText: 'Starting…',
      done: 0,
      total: 3,
    });
    const waiting = startedRun(7, 3, loading());
    expect(waiting.stageText).toBe('Waiting for the model to load…');
    expect(queuedRun(waiting, loading()).stageText).toBe('Waiting for the model to load…');
    expect(queuedRun(waiting, ready()).stageText).toBe('Queued behind another job…');
    const running = progressedRun(waiting, 'Encoding the database');
    expect(running).toMatchObject({ status: 'running', stageText: 'Encoding the database' });
    expect(advancedRun(running, 'Localized q1', { done: 1 })).toEqual({
      requestId: 7,
      status: 'running',
      stageText: 'Localized q1',
      done: 1,
      total: 3,
    });
  });

  it('cancel asks the worker once; a cancelling run keeps saying so while results still arrive', () => {
    const asked: number[] = [];
    const run: ModeRun & { elapsedMs: number } = { ...startedRun(9, 2, ready()), elapsedMs: 5 };
    const cancelling = cancelledRun(run, (id) => asked.push(id));
    expect(cancelling).toEqual({ ...run, status: 'cancelling', stageText: 'Cancelling…' });
    expect(cancelledRun(cancelling, (id) => asked.push(id))).toBeNull();
    expect(cancelledRun(null, (id) => asked.push(id))).toBeNull();
    expect(asked).toEqual([9]);
    expect(progressedRun(cancelling!, 'Decoding')).toBe(cancelling);
    expect(advancedRun(cancelling!, 'Localized q1', { done: 1, elapsedMs: 8 })).toEqual({
      ...run,
      status: 'cancelling',
      stageText: 'Cancelling…',
      done: 1,
      elapsedMs: 8,
    });
  });

  it('claims the events of its own requests only', () => {
    const own = new OwnRequests();
    own.add(3);
    const queued = (requestId: number): WorkerEvent => ({ type: 'queued', requestId, position: 1 });
    expect(own.requestOf(queued(3))).toBe(3);
    expect(own.requestOf(queued(4))).toBeNull();
    expect(own.requestOf({ type: 'error', requestId: null, code: 'internal', message: 'x' })).toBeNull();
    expect(own.requestOf({ type: 'ready' } as WorkerEvent)).toBeNull();
  });
});
