/**
 * What both modes share, in one small store of plain data: capabilities, settings, the model, the weights cache,
 * the messages. Each mode keeps its own store (web/pair/state.ts, web/video/state.ts) made with createStore here.
 * Views re-render from the slices they read; changing a view setting never touches a result, so it never re-runs
 * the network.
 */
import type { Settings } from './settings.ts';
import type {
  Capabilities,
  CacheEntryInfo,
  DownloadInfo,
  LoadedModelInfo,
  ProgressStage,
  TokenCacheEntryInfo,
} from '../../src/worker/protocol.ts';

export type MessageKind = 'error' | 'warning' | 'info';

export interface AppMessage {
  id: number;
  kind: MessageKind;
  text: string;
  /** What the message is about, so a newer message on the same topic replaces it. */
  topic: string;
}

export interface ModelLoading {
  requestId: number;
  label: string;
  stage: ProgressStage | null;
  stageText: string;
  download: DownloadInfo | null;
  queued: boolean;
}

export interface ModelState {
  /** The model the worker holds, or null. */
  loaded: LoadedModelInfo | null;
  /** A load in progress (download, session creation), or null. */
  loading: ModelLoading | null;
}

export interface CacheState {
  kind: string;
  entries: CacheEntryInfo[];
  usage: number | null;
  quota: number | null;
}

/** The map mode's persistent database token caches, as the worker reports them. */
export interface TokenCachesState {
  /** 'opfs', or 'memory' when nothing persists here (`reason` says why). */
  location: string;
  reason: string | null;
  entries: TokenCacheEntryInfo[];
}

export interface AppState {
  capabilities: Capabilities | null;
  settings: Settings;
  model: ModelState;
  messages: AppMessage[];
  cache: CacheState | null;
  tokenCaches: TokenCachesState | null;
}

export type Listener<S> = (state: S, previous: S) => void;

export interface Store<S> {
  get(): S;
  set(patch: Partial<S> | ((s: S) => Partial<S>)): void;
  subscribe(listener: Listener<S>): () => void;
}

export function createStore<S extends object>(initial: S): Store<S> {
  let state = initial;
  const listeners = new Set<Listener<S>>();
  return {
    get: () => state,
    set(patch) {
      const previous = state;
      const p = typeof patch === 'function' ? patch(state) : patch;
      state = { ...state, ...p };
      for (const l of [...listeners]) l(state, previous);
    },
    subscribe(listener) {
      listeners.add(listener);
      return () => listeners.delete(listener);
    },
  };
}

export function initialState(settings: Settings): AppState {
  return {
    capabilities: null,
    settings,
    model: { loaded: null, loading: null },
    messages: [],
    cache: null,
    tokenCaches: null,
  };
}

let messageId = 0;

/** Adds a message, replacing an earlier one with the same topic. */
export function withMessage(messages: AppMessage[], kind: MessageKind, topic: string, text: string): AppMessage[] {
  return [...messages.filter((m) => m.topic !== topic), { id: ++messageId, kind, topic, text }];
}

export function withoutTopic(messages: AppMessage[], topic: string): AppMessage[] {
  return messages.some((m) => m.topic === topic) ? messages.filter((m) => m.topic !== topic) : messages;
}
