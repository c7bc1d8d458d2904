/**
 * Where session creation's time goes: a runtime and a byte source wrapped so that every weights read and every
 * ORT session creation is timed, in order, against one clock. What is left of the total is our JS between them
 * (graph building, layout planning, freeing the staged buffers).
 */
import { type ByteSource, type SyncByteSource, canReadSync } from '../checkpoint/byte-source.ts';
import { canReadSyncView, type ViewByteSource } from '../checkpoint/sync-access-source.ts';
import type { OrtRuntime, PathLoadingRuntime } from '../model/runtime/types.ts';

export interface SessionStartStep {
  what: 'read' | 'ort-create';
  /** ms since the trace began. */
  startMs: number;
  ms: number;
  bytes?: number;
}

/** Per session (in creation order): weights read, ORT create, and our JS before it. */
export interface SessionStartSummary {
  totalMs: number;
  sessions: { readMs: number; readBytes: number; ortCreateMs: number; jsBeforeMs: number }[];
  readMs: number;
  ortCreateMs: number;
  /** totalMs minus reads and ORT creates. */
  otherMs: number;
}

export class SessionStartTrace {
  /** performance.now() when the trace began. */
  readonly t0 = performance.now();
  readonly steps: SessionStartStep[] = [];

  private async timed<T>(what: SessionStartStep['what'], job: () => Promise<T>, bytes?: (r: T) => number): Promise<T> {
    const start = performance.now();
    const r = await job();
    this.steps.push({ what, startMs: start - this.t0, ms: performance.now() - start, bytes: bytes?.(r) });
    return r;
  }

  /**
   * The source with its reads timed. A synchronous read is passed through untimed: onnxruntime-web calls it per
   * tensor inside InferenceSession.create (OnDemandBytes), so its time is part of 'ort-create'.
   */
  source(source: ByteSource): ByteSource | SyncByteSource | ViewByteSource {
    const read: ByteSource['read'] = (offset, length) =>
      this.timed(
        'read',
        () => source.read(offset, length),
        (b) => b.byteLength,
      );
    if (!canReadSync(source)) return { size: source.size, read };
    const readSync = (offset: number, length: number) => source.readSync(offset, length);
    if (!canReadSyncView(source)) return { size: source.size, read, readSync };
    return { size: source.size, read, readSync, readSyncView: (offset, length) => source.readSyncView(offset, length) };
  }

  runtime<R extends OrtRuntime>(runtime: R): R {
    const wrapped = Object.create(runtime) as R;
    wrapped.createSession = (model, data, config) =>
      this.timed('ort-create', () => runtime.createSession(model, data, config));
    const byPath = (runtime as Partial<PathLoadingRuntime>).createSessionFromPath;
    if (byPath)
      (wrapped as unknown as PathLoadingRuntime).createSessionFromPath = (path, config) =>
        this.timed('ort-create', () => byPath.call(runtime, path, config));
    return wrapped;
  }

  summary(): SessionStartSummary {
    const totalMs = performance.now() - this.t0;
    const sessions: SessionStartSummary['sessions'] = [];
    let cur = { readMs: 0, readBytes: 0, ortCreateMs: 0, jsBeforeMs: 0 };
    let lastEnd = 0;
    for (const s of this.steps) {
      cur.jsBeforeMs += Math.max(0, s.startMs - lastEnd);
      lastEnd = s.startMs + s.ms;
      if (s.what === 'read') {
        cur.readMs += s.ms;
        cur.readBytes += s.bytes ?? 0;
      } else {
        cur.ortCreateMs = s.ms;
        sessions.push(cur);
        cur = { readMs: 0, readBytes: 0, ortCreateMs: 0, jsBeforeMs: 0 };
      }
    }
    const readMs = sessions.reduce((n, s) => n + s.readMs, 0);
    const ortCreateMs = sessions.reduce((n, s) => n + s.ortCreateMs, 0);
    return { totalMs, sessions, readMs, ortCreateMs, otherMs: totalMs - readMs - ortCreateMs };
  }
}
