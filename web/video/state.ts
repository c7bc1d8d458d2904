/**
 * Video / image-set mode state: plain data (results included) plus the sampled frames' preview bitmaps, in one
 * store of its own (web/shell/state.ts's createStore). The shell's store keeps what both modes share (model,
 * settings, messages). The 3D scene is not in here; it subscribes like every other view, so changing a display
 * setting (frustum size, selection) never touches the results and never re-runs the network.
 */
import type { IgnoredFile } from './sources/image-set.ts';
import type { FrameLocalization, LocalizeSummary, Resolution } from '../../src/worker/protocol.ts';
import type { ModeRun } from '../shell/mode-run.ts';

/** Video sampling as the user chose it: the reference's, a frame count, or a rate. */
export type SamplingForm = { mode: 'reference' } | { mode: 'count'; count: number } | { mode: 'fps'; fps: number };

export interface VideoSourceInfo {
  kind: 'video';
  name: string;
  /** 'H.264', 'VP9', ... */
  codecName: string;
  codecString: string | null;
  container: string;
  width: number;
  height: number;
  frameCount: number;
  fps: number;
  durationS: number;
  decodePath: 'webcodecs' | 'media-element';
}

export interface ImageSetInfo {
  kind: 'images';
  /** Label for the set (the folder, or "12 images"). */
  name: string;
  count: number;
  /** Files left out, with why. */
  ignored: IgnoredFile[];
}

export type SourceInfo = VideoSourceInfo | ImageSetInfo;

/** One sampled frame (a video frame or an image) in sequence order. */
export interface FrameItem {
  /** Position in the sequence (the localization's frame index). */
  position: number;
  /** frame_0024.png (video, as the CLI names it) or the file name. */
  name: string;
  /** Video frame index (presentation order), or the image's position. */
  sourceIndex: number;
  /**
   * Seconds: the video frame's presentation time from the first frame, or an image's numeric file name (kept as
   * written, e.g. TUM's "1341847980.722988"), else its position.
   */
  timestamp: number | string;
  /** Full size (display size of a video). */
  width: number;
  height: number;
  /** A small copy for the strip, the frame view and the frustum texture. Owned by the state (closed on replace). */
  preview: ImageBitmap;
}

export interface SourceLoading {
  text: string;
  done: number;
  total: number | null;
}

export type BaselineForm = { mode: 'unit' } | { mode: 'metres'; text: string };

export interface ActiveRun extends ModeRun {
  elapsedMs: number;
  etaMs: number | null;
}

/** What a run was made with (the results are read against this, not against the current form). */
export interface RunSetup {
  keyframes: [number, number];
  sequential: boolean;
  baseline: number | null;
  resolution: Resolution;
  /** Model label, backend and dtype as the worker reported them when the run was sent. */
  model: string;
  backend: string;
  dtype: string;
  /** Frames and source the run used (the same objects as the state's, while they are current). */
  frames: FrameItem[];
  source: SourceInfo;
}

export interface RunOutcome {
  status: 'done' | 'cancelled' | 'failed';
  summary: LocalizeSummary | null;
  elapsedMs: number;
  /** Frames localized. */
  localized: number;
}

export interface VideoModeState {
  source: SourceInfo | null;
  frames: FrameItem[];
  loading: SourceLoading | null;
  sampling: SamplingForm;
  /** Chosen keyframes (positions); null: the default, first and last frame. */
  keyframes: [number, number] | null;
  baseline: BaselineForm;
  sequential: boolean;
  frustumScale: number;
  /** Draw the selected frame's motion-averaging rays and rotation candidates in the 3D view. */
  showMotion: boolean;
  /** Selected frame (position), shown in the frame view and highlighted in the 3D view and the strip. */
  selected: number | null;
  run: ActiveRun | null;
  /** The setup of the results shown (the running run's or the last one's), null before any run. */
  setup: RunSetup | null;
  /** Results by position for `setup.frames`; null where a frame has no result (yet). */
  results: Array<FrameLocalization | null>;
  /** Increases when the results are cleared (a new run or new frames): the scene starts over. */
  resultsEpoch: number;
  outcome: RunOutcome | null;
}

export const DEFAULT_FRUSTUM_SCALE = 0.12;

export function initialVideoState(): VideoModeState {
  return {
    source: null,
    frames: [],
    loading: null,
    sampling: { mode: 'reference' },
    keyframes: null,
    baseline: { mode: 'unit' },
    sequential: false,
    frustumScale: DEFAULT_FRUSTUM_SCALE,
    showMotion: true,
    selected: null,
    run: null,
    setup: null,
    results: [],
    resultsEpoch: 0,
    outcome: null,
  };
}

/** The keyframes a run would use: the chosen ones, else the first and the last frame; null under 2 frames. */
export function effectiveKeyframes(s: Pick<VideoModeState, 'keyframes' | 'frames'>): [number, number] | null {
  const n = s.frames.length;
  if (n < 2) return null;
  if (s.keyframes && s.keyframes.every((k) => k >= 0 && k < n) && s.keyframes[0] !== s.keyframes[1]) return s.keyframes;
  return [0, n - 1];
}

/** Sets keyframe A or B to `position`; picking the other keyframe's frame swaps them. */
export function withKeyframe(current: [number, number], which: 'A' | 'B', position: number): [number, number] {
  const [a, b] = current;
  if (which === 'A') return position === b ? [b, a] : [position, b];
  return position === a ? [b, a] : [a, position];
}

/** The baseline in metres, null for the unit baseline, or an error sentence for a bad entry. */
export function parseBaseline(form: BaselineForm): { metres: number | null } | { error: string } {
  if (form.mode === 'unit') return { metres: null };
  const t = form.text.trim();
  const v = Number(t);
  if (t === '' || !Number.isFinite(v) || v <= 0)
    return { error: 'The baseline must be a distance in metres greater than 0.' };
  return { metres: v };
}

/** A sampling form that can be used, or an error sentence. */
export function checkSampling(form: SamplingForm): string | null {
  if (form.mode === 'count' && !(Number.isInteger(form.count) && form.count >= 2))
    return 'The frame count must be a whole number of at least 2.';
  if (form.mode === 'fps' && !(Number.isFinite(form.fps) && form.fps > 0))
    return 'The rate must be a number of frames per second greater than 0.';
  return null;
}
