/**
 * Messages between the benchmark page and its worker. One worker runs one backend configuration and is then
 * terminated, so every configuration starts from a fresh ORT instance (its own WASM thread count, no memory left
 * over from the one before).
 */
import type { SyncReadPath } from '../../src/checkpoint/sync-access-source.ts';
import type { BackendBenchRun, PairBenchProgress, PairRunTimings } from '../../src/bench/stages.ts';
import type { Reloc3rConfig } from '../../src/model/config.ts';
import type { SessionMemoryOptions } from '../../src/model/runtime/types.ts';
import type { SessionStartSummary } from '../../src/bench/session-start.ts';

/** The weights as the worker gets them: a Blob (generated, cached or opened here) or a URL ORT fetches itself. */
export type BenchWeights = { kind: 'blob'; blob: Blob } | { kind: 'url'; url: string };

export interface BenchModel {
  /** What the table says about the model, e.g. 'random weights, small (golden) architecture'. */
  label: string;
  /** 'random-small' | 'random-full' | 'cached:Reloc3r-512' | 'url' */
  source: string;
  config: Reloc3rConfig;
  weights: BenchWeights;
  weightsBytes: number;
}

export interface BenchConfig {
  /** Stable id, e.g. 'wasm', 'webgpu-fp32', 'webgpu-fp16'. */
  id: string;
  label: string;
  backend: 'wasm' | 'webgpu';
  computeType: 'float32' | 'float16';
  /** ort.env.wasm.numThreads for this worker. */
  threads: number;
  /**
   * How the sessions get the weights. 'app' (default): what the app's worker does, each session's byte ranges
   * read from the file (a Blob's slices; for a URL, Range requests); 'url-whole-file': the earlier path, both
   * sessions given the whole file by URL (ORT fetches it once per session).
   */
  loading?: 'app' | 'url-whole-file';
  /** ORT memory options to measure; unset: Reloc3rModel's defaults. */
  sessionMemory?: SessionMemoryOptions;
  /** Sessions the encoder is split into (Reloc3rModelOptions.encoderParts); unset: the app's (encoderPartsFor). */
  encoderParts?: number;
  /**
   * 'on-demand' (unset): ORT reads each tensor from the source as it creates a session (OnDemandBytes, FileReaderSync
   * over the Blob); 'sync-access-handle' (the app's when its weights are in OPFS): the same through OPFS access
   * handles into one reused buffer; 'staged': each session's ranges are first read into JS buffers (the earlier path).
   */
  weightsReading?: 'on-demand' | 'staged' | 'sync-access-handle';
  /** Report the wasm heap after each session and pair ('probe: ...' status lines; footprint --probe). */
  memoryProbe?: boolean;
  /** onnxruntime-web build of WASM sessions: 'cpu' (onnxruntime-web/wasm) or 'default' (JSEP); unset: the app's. */
  ortBuild?: 'cpu' | 'default';
  /** Start ORT in the background as the app's worker does (OrtRuntime.prepare); default true. */
  prepare?: boolean;
  /** Time each weights read and ORT session creation ('steps'), and also keep ORT's verbose log ('ort-log'). */
  trace?: 'steps' | 'ort-log';
}

/** What a traced configuration reports with its sessions (BenchConfig.trace). */
export interface BenchStartTrace {
  summary: SessionStartSummary;
  /** The ORT build the sessions ran on. */
  ortBuild: 'cpu' | 'default';
  /** How the synchronous reads went (null: none, staged or by URL), and why access handles were not used. */
  weightsRead: SyncReadPath | null;
  weightsReadFallback: string | null;
  /** ORT log lines, each `<ms since the trace began> <text>` ('ort-log' only). */
  ortLog: string[];
}

export interface BenchJob {
  model: BenchModel;
  config: BenchConfig;
  modes: (224 | 512)[];
  runs: number;
  warmup: number;
  /** The encoded image pair (decoded in the worker, as the app does). */
  images: [Blob, Blob];
  /**
   * Stepwise: after creating the sessions, run one pair per 'pair' request (a driver interleaves backends round
   * by round) until 'finish'; `modes`, `runs` and `warmup` are then unused.
   */
  stepwise?: boolean;
}

export type BenchWorkerRequest =
  { type: 'run'; job: BenchJob } | { type: 'pair'; mode: 224 | 512 } | { type: 'finish' };

export type BenchWorkerEvent =
  | { type: 'status'; message: string }
  | { type: 'created'; sessionCreateMs: number; startTrace?: BenchStartTrace }
  | { type: 'progress'; mode: 224 | 512; progress: PairBenchProgress }
  /** One resolution finished: the run so far (for a live table). */
  | { type: 'partial'; run: BackendBenchRun }
  /** Stepwise: one pair's timings. */
  | { type: 'pair-done'; timings: PairRunTimings; finite: boolean }
  | { type: 'done'; run: BackendBenchRun }
  | { type: 'error'; message: string; run: BackendBenchRun | null };
