/** The machine a benchmark ran on, and Linux process memory figures (from /proc). */
import { execFileSync } from 'node:child_process';
import { existsSync, readdirSync, readFileSync } from 'node:fs';
import { cpus, release, totalmem } from 'node:os';
import { join } from 'node:path';

export interface MachineInfo {
  cpu: string;
  logicalCores: number;
  ramGiB: number;
  os: string;
  node: string;
  onnxruntimeNode: string;
  onnxruntimeWeb: string;
  chromium: string | null;
  /** 1-minute load average when the run started (other jobs on the machine skew timings). */
  loadAverage: number | null;
}

function readText(path: string): string | null {
  try {
    return readFileSync(path, 'utf8');
  } catch {
    return null;
  }
}

function packageVersion(repoRoot: string, name: string): string {
  const text = readText(join(repoRoot, 'node_modules', name, 'package.json'));
  return text ? (JSON.parse(text) as { version: string }).version : 'not installed';
}

function osName(): string {
  const pretty = /^PRETTY_NAME="?([^"\n]+)"?/m.exec(readText('/etc/os-release') ?? '')?.[1];
  return `${pretty ?? process.platform}, kernel ${release()}`;
}

/** `chromium --version` of the browser the bench drives, or null when it is missing. */
export function chromiumVersion(executable = '/usr/bin/chromium'): string | null {
  if (!existsSync(executable)) return null;
  try {
    return execFileSync(executable, ['--version'], {
      encoding: 'utf8',
      stdio: ['ignore', 'pipe', 'ignore'],
      timeout: 20_000,
    }).trim();
  } catch {
    return null;
  }
}

export function machineInfo(repoRoot: string): MachineInfo {
  const load = readText('/proc/loadavg');
  return {
    cpu: cpus()[0]?.model.trim() ?? 'unknown CPU',
    logicalCores: cpus().length,
    ramGiB: Math.round((totalmem() / 2 ** 30) * 10) / 10,
    os: osName(),
    node: process.version,
    onnxruntimeNode: packageVersion(repoRoot, 'onnxruntime-node'),
    onnxruntimeWeb: packageVersion(repoRoot, 'onnxruntime-web'),
    chromium: chromiumVersion(),
    loadAverage: load ? Number(load.split(' ')[0]) : null,
  };
}

function statusField(text: string | null, field: string): number | null {
  const m = text ? new RegExp(`^${field}:\\s+(\\d+) kB`, 'm').exec(text) : null;
  return m ? Number(m[1]) : null;
}

/** A process's peak (VmHWM) or current (VmRSS) resident set in MiB; NaN off Linux or when it is gone. */
export function statusMb(pid: number | 'self', field: 'VmHWM' | 'VmRSS'): number {
  const kb = statusField(readText(`/proc/${pid}/status`), field);
  return kb === null ? NaN : Math.round(kb / 1024);
}

/** This process's peak resident set (VmHWM) in MiB; NaN off Linux. */
export const peakRssMb = (): number => statusMb('self', 'VmHWM');

/** This process's resident set now (VmRSS) in MiB; NaN off Linux. */
export const rssMb = (): number => statusMb('self', 'VmRSS');

/** PIDs of `root` and all its descendants (from /proc/<pid>/stat parent links). */
export function processTree(root: number): number[] {
  const parent = new Map<number, number>();
  for (const name of readdirSync('/proc')) {
    if (!/^\d+$/.test(name)) continue;
    const stat = readText(`/proc/${name}/stat`);
    if (!stat) continue;
    // pid (comm) state ppid ...; comm may contain spaces and parentheses, so split after the last ')'.
    const ppid = Number(stat.slice(stat.lastIndexOf(')') + 2).split(' ')[1]);
    parent.set(Number(name), ppid);
  }
  const out = [root];
  for (let i = 0; i < out.length; i++) for (const [pid, pp] of parent) if (pp === out[i]) out.push(pid);
  return out;
}

/** Proportional set size (shared pages split among sharers) of each process, in KiB; missing processes are skipped. */
export function pssKb(pids: readonly number[]): Map<number, number> {
  const out = new Map<number, number>();
  for (const pid of pids) {
    const m = /^Pss:\s+(\d+) kB/m.exec(readText(`/proc/${pid}/smaps_rollup`) ?? '');
    if (m) out.set(pid, Number(m[1]));
  }
  return out;
}

/** The command line of a process (NUL-separated args joined by spaces), '' when gone. */
export function commandLine(pid: number): string {
  return (readText(`/proc/${pid}/cmdline`) ?? '').split('\0').join(' ');
}

/** Samplers running now, and how many withSamplingPaused calls are open (> 0: nobody samples). */
const runningSamplers = new Set<() => void>();
let pauses = 0;

/**
 * Runs `fn` with every tree sampler paused, then has each take one sample. Reading a Chromium renderer's
 * smaps_rollup walks its whole address space (terabytes reserved for wasm and V8): 30-60 ms of kernel time per read,
 * so sampling two open browsers every 250 ms took ~35% of a core from the timed pairs on a 2-core machine. A timed
 * run's growth stays visible afterwards (a wasm heap never shrinks), so the sample at the end still sees it.
 */
export async function withSamplingPaused<T>(fn: () => Promise<T>): Promise<T> {
  pauses++;
  try {
    return await fn();
  } finally {
    pauses--;
    if (pauses === 0) for (const sample of runningSamplers) sample();
  }
}

/**
 * Samples a process tree's memory every `intervalMs` until stopped (not while withSamplingPaused runs): the peak of
 * the summed PSS of its processes (those whose command line `include` accepts), the peak PSS of the largest single
 * one (with its --type=, e.g. renderer), and how many samples were taken.
 */
export function sampleTreeMemory(
  root: number,
  options: { intervalMs?: number; include?: (cmdline: string) => boolean } = {},
): { stop(): { totalPeakMb: number; largestPeakMb: number; largestType: string; samples: number } } {
  let totalPeak = 0;
  let largestPeak = 0;
  let largestType = '';
  let samples = 0;
  const include = options.include ?? (() => true);
  const sample = (): void => {
    samples++;
    const pss = pssKb(processTree(root).filter((pid) => include(commandLine(pid))));
    let total = 0;
    for (const [pid, kb] of pss) {
      total += kb;
      if (kb > largestPeak) {
        largestPeak = kb;
        largestType = /--type=(\S+)/.exec(commandLine(pid))?.[1] ?? 'browser';
      }
    }
    totalPeak = Math.max(totalPeak, total);
  };
  sample();
  runningSamplers.add(sample);
  const timer = setInterval(() => {
    if (pauses === 0) sample();
  }, options.intervalMs ?? 250);
  return {
    stop() {
      clearInterval(timer);
      runningSamplers.delete(sample);
      sample();
      return {
        totalPeakMb: Math.round(totalPeak / 1024),
        largestPeakMb: Math.round(largestPeak / 1024),
        largestType,
        samples,
      };
    },
  };
}
