/**
 * Where a Chromium process tree's memory is, for `reloc3r bench footprint --probe`: the summed PSS per process
 * type (browser, renderer, gpu-process, utility) sampled every 250 ms, the breakdown at the tree's peak, and
 * snapshots at named moments (the bench worker's 'probe:' lines: after each session, after each pair) that add the
 * renderer's wasm heap as resident in memory (its largest read-write mapping).
 */
import { readFileSync } from 'node:fs';
import { commandLine, processTree, pssKb } from './machine.ts';

export interface ProbeSnapshot {
  what: string;
  /** MiB PSS per process type, summed over processes of that type. */
  byType: Record<string, number>;
  totalMb: number;
  /** Resident MiB of the largest mapping of any renderer (the wasm heap). */
  wasmHeapRssMb: number | null;
}

export interface TreeProbe {
  mark(what: string): void;
  stop(): { peak: ProbeSnapshot; marks: ProbeSnapshot[] };
}

const kbToMb = (kb: number): number => Math.round(kb / 1024);

function typeOf(pid: number): string {
  return /--type=(\S+)/.exec(commandLine(pid))?.[1] ?? 'browser';
}

/**
 * Rss of the largest read-write mapping in /proc/PID/smaps, in KiB: the wasm heap, committed inside V8's sandbox
 * reservation (which is larger, but mostly inaccessible).
 */
function largestMappingRssKb(pid: number): number | null {
  let text: string;
  try {
    text = readFileSync(`/proc/${pid}/smaps`, 'utf8');
  } catch {
    return null;
  }
  let best = { size: 0, rss: 0 };
  let size = 0;
  let writable = false;
  for (const line of text.split('\n')) {
    const header = /^[0-9a-f]+-[0-9a-f]+ (\S+) /.exec(line);
    if (header) writable = header[1].startsWith('rw');
    else if (line.startsWith('Size:')) size = Number(/(\d+)/.exec(line)?.[1]);
    else if (writable && line.startsWith('Rss:') && size > best.size)
      best = { size, rss: Number(/(\d+)/.exec(line)?.[1]) };
  }
  return best.size > 0 ? best.rss : null;
}

function byType(root: number): { byType: Record<string, number>; totalKb: number; renderers: number[] } {
  const pids = processTree(root);
  const pss = pssKb(pids);
  const out: Record<string, number> = {};
  const renderers: number[] = [];
  let totalKb = 0;
  for (const [pid, kb] of pss) {
    const type = typeOf(pid);
    if (type === 'renderer') renderers.push(pid);
    out[type] = (out[type] ?? 0) + kb;
    totalKb += kb;
  }
  return { byType: out, totalKb, renderers };
}

function snapshot(root: number, what: string): ProbeSnapshot {
  const s = byType(root);
  const heaps = s.renderers.map(largestMappingRssKb).filter((x): x is number => x !== null);
  return {
    what,
    byType: Object.fromEntries(Object.entries(s.byType).map(([k, v]) => [k, kbToMb(v)])),
    totalMb: kbToMb(s.totalKb),
    wasmHeapRssMb: heaps.length ? kbToMb(Math.max(...heaps)) : null,
  };
}

export function probeTree(root: number, intervalMs = 250): TreeProbe {
  const marks: ProbeSnapshot[] = [snapshot(root, 'idle page')];
  let peak = marks[0];
  let phase = 'after idle page';
  const sample = (): void => {
    const s = snapshot(root, `peak (during: ${phase})`);
    if (s.totalMb > peak.totalMb) peak = s;
  };
  const timer = setInterval(sample, intervalMs);
  return {
    mark(what) {
      const s = snapshot(root, what);
      marks.push(s);
      if (s.totalMb > peak.totalMb) peak = { ...s, what: `peak (at: ${what})` };
      phase = `after ${what}`;
    },
    stop() {
      clearInterval(timer);
      sample();
      return { peak, marks };
    },
  };
}
