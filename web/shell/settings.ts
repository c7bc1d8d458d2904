/**
 * User settings that survive reloads (localStorage): model choice, model server, resolution, backend, precision
 * and WASM thread preferences, frustum scale. Anything unreadable falls back to the defaults, field by field.
 * Precision and threads default to 'auto': decided by measurement (run-choice.ts).
 */
import { DEFAULT_HF_ENDPOINT, isModelId, type ModelId } from '../../src/weights/catalog.ts';
import type { BackendPreference, DtypePreference, ModelServer, Resolution } from '../../src/worker/protocol.ts';

export type ModelChoice = ModelId | 'local';
/** A precision, or 'auto': fp32 on WebGPU, on WASM by measurement (src/worker/thread-choice.ts defaultWasmDtype). */
export type DtypeSetting = DtypePreference | 'auto';
/** A WASM thread count, or 'auto': the calibration's choice (the rule until it has run). */
export type ThreadsSetting = 'auto' | number;
export const MAX_THREADS_SETTING = 16;

export interface Settings {
  modelChoice: ModelChoice;
  server: ModelServer;
  resolution: Resolution;
  backend: BackendPreference;
  dtype: DtypeSetting;
  wasmThreads: ThreadsSetting;
  frustumScale: number;
}

export const DEFAULT_SETTINGS: Readonly<Settings> = Object.freeze({
  modelChoice: 'Reloc3r-224',
  server: Object.freeze({ kind: 'hub', url: DEFAULT_HF_ENDPOINT }) as ModelServer,
  resolution: 224,
  backend: 'auto',
  dtype: 'auto',
  wasmThreads: 'auto',
  frustumScale: 0.3,
});

export const SETTINGS_KEY = 'reloc3r.settings.v1';

export interface StorageLike {
  getItem(key: string): string | null;
  setItem(key: string, value: string): void;
}

function pick<T>(value: unknown, ok: (v: unknown) => v is T, fallback: T): T {
  return ok(value) ? value : fallback;
}

const isResolution = (v: unknown): v is Resolution => v === 224 || v === 512;
const isBackend = (v: unknown): v is BackendPreference => v === 'auto' || v === 'webgpu' || v === 'wasm';
const isDtype = (v: unknown): v is DtypeSetting => v === 'auto' || v === 'fp32' || v === 'fp16' || v === 'q8';
const isThreads = (v: unknown): v is ThreadsSetting =>
  v === 'auto' || (Number.isInteger(v) && (v as number) >= 1 && (v as number) <= MAX_THREADS_SETTING);
const isChoice = (v: unknown): v is ModelChoice => v === 'local' || (typeof v === 'string' && isModelId(v));
const isScale = (v: unknown): v is number => typeof v === 'number' && Number.isFinite(v) && v >= 0.02 && v <= 2;

/** A usable http(s) URL, or null. */
export function normalizeServerUrl(url: string): string | null {
  const t = url.trim();
  if (!t) return null;
  try {
    const u = new URL(t);
    return u.protocol === 'http:' || u.protocol === 'https:' ? t.replace(/\/+$/, '') : null;
  } catch {
    return null;
  }
}

export function parseSettings(text: string | null): Settings {
  const d = DEFAULT_SETTINGS;
  let raw: Record<string, unknown> = {};
  try {
    const v: unknown = text ? JSON.parse(text) : {};
    if (v && typeof v === 'object' && !Array.isArray(v)) raw = v as Record<string, unknown>;
  } catch {
    /* defaults */
  }
  const s = (raw.server ?? {}) as Record<string, unknown>;
  const url = typeof s.url === 'string' ? normalizeServerUrl(s.url) : null;
  return {
    modelChoice: pick(raw.modelChoice, isChoice, d.modelChoice),
    server: { kind: s.kind === 'folder' ? 'folder' : 'hub', url: url ?? d.server.url },
    resolution: pick(raw.resolution, isResolution, d.resolution),
    backend: pick(raw.backend, isBackend, d.backend),
    dtype: pick(raw.dtype, isDtype, d.dtype),
    wasmThreads: pick(raw.wasmThreads, isThreads, d.wasmThreads),
    frustumScale: pick(raw.frustumScale, isScale, d.frustumScale),
  };
}

export function loadSettings(storage: StorageLike | null): Settings {
  try {
    return parseSettings(storage?.getItem(SETTINGS_KEY) ?? null);
  } catch {
    return parseSettings(null);
  }
}

export function saveSettings(storage: StorageLike | null, settings: Settings): void {
  try {
    storage?.setItem(SETTINGS_KEY, JSON.stringify(settings));
  } catch {
    /* private mode or quota: settings just do not persist */
  }
}
