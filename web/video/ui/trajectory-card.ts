/**
 * The trajectory card: TrajectoryScene (src/viewer) with every localized frame's frustum (its preview as texture)
 * streaming in, the trajectory line, keyframes and degenerate frames marked; next to it the selected frame with
 * its pose; below, a scrubber (with step and play) and the thumbnail strip. Scrubber, strip and 3D view share one
 * selection: moving the scrubber or clicking a thumbnail selects that frame in the 3D view and shows it; clicking
 * a frustum selects its frame. Display settings (frustum size, selection, reset view) never touch the results.
 */
import { translationOf } from '../../../src/geometry/mat4.ts';
import { summarizePose } from '../../../src/geometry/pose-summary.ts';
import { HIGHLIGHT_COLOR, TRAJECTORY_COLORS, TrajectoryScene } from '../../../src/viewer/index.ts';
import { formatFixed, formatVector } from '../../ui/format.ts';
import { legendItem, sceneStage } from '../../ui/scene-stage.ts';
import { stat } from '../../ui/stat.ts';
import { h, setText, show, uniqueId } from '../../ui/dom.ts';
import type { Store } from '../../shell/state.ts';
import type { VideoActions } from '../controller.ts';
import { motionOverlayData } from '../../motion-explain/view-explanation.ts';
import { explainFrame } from '../explain/frame-explanation.ts';
import { effectiveKeyframes, type FrameItem, type VideoModeState } from '../state.ts';

const STRIP_HEIGHT = 54;

function drawInto(canvas: HTMLCanvasElement, image: ImageBitmap, height?: number): void {
  const hgt = height ?? image.height;
  const w = Math.max(1, Math.round((hgt * image.width) / image.height));
  canvas.width = w;
  canvas.height = hgt;
  canvas.getContext('2d')?.drawImage(image, 0, 0, w, hgt);
}

function timeText(f: FrameItem, isVideo: boolean): string {
  if (!isVideo) return '';
  const t = typeof f.timestamp === 'number' ? f.timestamp : Number(f.timestamp);
  return ` · t = ${t.toFixed(2)} s`;
}

export function trajectoryCard(store: Store<VideoModeState>, actions: VideoActions): HTMLElement {
  const view = sceneStage({
    canvasLabel: '3D view of the camera trajectory',
    testId: 'trajectory-scene',
    emptyText: 'Every frame’s camera appears here as it is localized.',
    hint: 'Drag to orbit, scroll to zoom, right-drag to pan; click a camera to select its frame.',
    stageClassName: 'trajectory',
    sizeLabel: 'Camera size',
    sizeRange: { min: 0.02, max: 0.5, step: 0.01 },
    onSize: (size) => actions.setFrustumScale(size),
    withoutScene: 'Poses and exports still work.',
    createScene: (canvas) =>
      new TrajectoryScene(canvas, { frustumScale: store.get().frustumScale, onSelect: (i) => actions.select(i) }),
  });
  const { scene, canvas } = view;
  canvas.dataset.frames = '0';

  // Selected frame
  const frameCanvas = h('canvas', {
    class: 'frame-canvas',
    role: 'img',
    'aria-label': 'Selected frame',
    'data-testid': 'frame-view',
  });
  const frameTitle = h('div', { class: 'frame-title', 'data-testid': 'frame-title' });
  const frameStats = h('dl', { class: 'stats small frame-stats', 'data-testid': 'frame-pose' });
  const frameEmpty = h('p', { class: 'hint' }, 'No frames yet.');
  const framePanel = h(
    'div',
    { class: 'frame-panel' },
    h('div', { class: 'frame-box' }, frameCanvas, frameEmpty),
    frameTitle,
    frameStats,
  );

  // Scrubber
  const scrubId = uniqueId('scrubber');
  const scrub = h('input', {
    id: scrubId,
    type: 'range',
    min: '0',
    max: '0',
    step: '1',
    value: '0',
    class: 'scrubber',
    'aria-label': 'Frame scrubber',
  });
  scrub.addEventListener('input', () => actions.select(Number(scrub.value)));
  const prev = h(
    'button',
    { type: 'button', class: 'small', 'aria-label': 'Previous frame', onclick: () => step(-1) },
    '‹',
  );
  const next = h('button', { type: 'button', class: 'small', 'aria-label': 'Next frame', onclick: () => step(1) }, '›');
  const play = h(
    'button',
    { type: 'button', class: 'small', 'aria-label': 'Play frames', onclick: () => togglePlay() },
    '▶',
  );
  const scrubText = h('span', { class: 'mono scrub-text', 'data-testid': 'scrub-text' });
  const scrubRow = h('div', { class: 'scrub-row' }, play, prev, scrub, next, scrubText);

  const strip = h('ol', { class: 'strip', 'aria-label': 'Frame strip', 'data-testid': 'frame-strip' });

  const legend = h(
    'div',
    { class: 'legend' },
    legendItem(TRAJECTORY_COLORS.frame, 'Frame'),
    legendItem(TRAJECTORY_COLORS.keyframe, 'Keyframe (A = world origin)'),
    legendItem(TRAJECTORY_COLORS.degenerate, 'Degenerate (position unreliable)'),
    legendItem(HIGHLIGHT_COLOR, 'Selected'),
    legendItem(TRAJECTORY_COLORS.line, 'Trajectory'),
  );

  const element = h(
    'section',
    { class: 'card viewer', 'aria-labelledby': 'trajectory-heading' },
    h('div', { class: 'card-head' }, h('h2', { id: 'trajectory-heading' }, 'Trajectory'), view.toolbar),
    h('div', { class: 'trajectory-grid' }, h('div', { class: 'trajectory-3d' }, view.stage, legend), framePanel),
    scrubRow,
    strip,
  );

  function step(d: number): void {
    const s = store.get();
    if (!s.frames.length) return;
    const cur = s.selected ?? 0;
    actions.select(Math.max(0, Math.min(s.frames.length - 1, cur + d)));
  }

  let timer: ReturnType<typeof setTimeout> | null = null;
  function stopPlay(): void {
    if (timer !== null) clearTimeout(timer);
    timer = null;
    setText(play, '▶');
    play.setAttribute('aria-label', 'Play frames');
  }
  function togglePlay(): void {
    if (timer !== null) {
      stopPlay();
      return;
    }
    const s = store.get();
    if (s.frames.length < 2) return;
    if ((s.selected ?? 0) >= s.frames.length - 1) actions.select(0);
    setText(play, '❚❚');
    play.setAttribute('aria-label', 'Pause');
    const tick = (): void => {
      const st = store.get();
      const cur = st.selected ?? 0;
      if (cur >= st.frames.length - 1) {
        stopPlay();
        return;
      }
      const a = st.frames[cur].timestamp;
      const b = st.frames[cur + 1].timestamp;
      const dt = typeof a === 'number' && typeof b === 'number' && st.source?.kind === 'video' ? (b - a) * 1000 : 200;
      timer = setTimeout(
        () => {
          actions.select(cur + 1);
          tick();
        },
        Math.max(60, Math.min(600, dt)),
      );
    };
    tick();
  }

  // Strip items, rebuilt when the frames change.
  let stripFor: FrameItem[] | null = null;
  let items: HTMLButtonElement[] = [];
  const buildStrip = (frames: FrameItem[]): void => {
    stripFor = frames;
    items = frames.map((f) => {
      const thumb = h('canvas', { class: 'strip-thumb', 'aria-hidden': 'true' });
      drawInto(thumb, f.preview, STRIP_HEIGHT);
      const button = h(
        'button',
        {
          type: 'button',
          class: 'strip-item',
          'data-position': String(f.position),
          onclick: () => actions.select(f.position),
        },
        thumb,
        h('span', { class: 'strip-mark', 'aria-hidden': 'true' }),
        h('span', { class: 'strip-num', 'aria-hidden': 'true' }, String(f.position)),
      );
      return button;
    });
    strip.replaceChildren(...items.map((b) => h('li', {}, b)));
  };

  let epoch = -1;
  const added = new Set<number>();
  let shownFrame: FrameItem | null = null;

  const render = (s: VideoModeState, prevState: VideoModeState | null): void => {
    if (s.frustumScale !== prevState?.frustumScale) {
      view.sizeInput.value = String(s.frustumScale);
      scene?.setFrustumScale(s.frustumScale);
    }
    if (s.frames !== stripFor) {
      stopPlay();
      buildStrip(s.frames);
    }
    // Results -> scene (only what is new; a new epoch starts over).
    if (s.resultsEpoch !== epoch) {
      epoch = s.resultsEpoch;
      added.clear();
      scene?.clear();
    }
    if (s.results !== prevState?.results && s.setup) {
      s.results.forEach((r, i) => {
        if (!r || added.has(i)) return;
        added.add(i);
        const f = s.setup!.frames[i];
        scene?.addFrame({
          index: i,
          camToWorld: r.camToWorld,
          image: f.preview,
          aspect: f.width / f.height,
          degenerate: r.degenerate,
          isKeyframe: r.role !== 'query',
        });
      });
    }
    canvas.dataset.frames = String(added.size);
    view.showEmpty(added.size === 0);
    view.reset.disabled = added.size === 0 || !scene;
    if (scene && scene.selectedIndex !== s.selected) scene.selectFrame(s.selected);
    if (
      scene &&
      (s.selected !== prevState?.selected ||
        s.results !== prevState?.results ||
        s.showMotion !== prevState?.showMotion ||
        s.frustumScale !== prevState?.frustumScale)
    ) {
      const e =
        s.showMotion && s.setup && s.selected !== null ? explainFrame(s.results, s.setup.keyframes, s.selected) : null;
      scene.setMotionOverlay(e ? motionOverlayData(e, s.frustumScale) : null);
    }

    // Strip state
    const kf = effectiveKeyframes(s);
    items.forEach((b, i) => {
      const r = s.results[i] ?? null;
      const f = s.frames[i];
      const role = kf && i === kf[0] ? 'A' : kf && i === kf[1] ? 'B' : '';
      b.classList.toggle('selected', s.selected === i);
      b.setAttribute('aria-pressed', String(s.selected === i));
      b.classList.toggle('kf-a', role === 'A');
      b.classList.toggle('kf-b', role === 'B');
      b.classList.toggle('done', r !== null && !r.degenerate);
      b.classList.toggle('degenerate', r?.degenerate === true);
      const mark = b.children[1] as HTMLElement;
      setText(mark, role);
      const state = r ? (r.degenerate ? ', localized (degenerate)' : ', localized') : '';
      b.setAttribute('aria-label', `Frame ${i}: ${f.name}${role ? `, keyframe ${role}` : ''}${state}`);
    });
    if (s.selected !== prevState?.selected && s.selected !== null) {
      items[s.selected]?.scrollIntoView?.({ block: 'nearest', inline: 'nearest' });
    }

    // Scrubber
    const n = s.frames.length;
    scrub.max = String(Math.max(0, n - 1));
    scrub.disabled = n === 0;
    prev.disabled = next.disabled = play.disabled = n < 2;
    if (s.selected !== null) scrub.value = String(s.selected);
    const isVideo = s.source?.kind === 'video';
    const sel = s.selected !== null ? s.frames[s.selected] : null;
    setText(scrubText, sel ? `${s.selected! + 1} / ${n}${timeText(sel, isVideo)}` : '');
    scrub.setAttribute('aria-valuetext', sel ? `Frame ${s.selected}: ${sel.name}` : 'no frames');

    // Selected frame view
    if (sel !== shownFrame) {
      shownFrame = sel;
      show(frameCanvas, sel !== null);
      show(frameEmpty, sel === null);
      if (sel) {
        drawInto(frameCanvas, sel.preview);
        frameCanvas.setAttribute('aria-label', `Selected frame: ${sel.name}`);
      }
    }
    if (!sel) {
      setText(frameTitle, '');
      frameStats.replaceChildren();
      return;
    }
    const result = s.setup && s.setup.frames === s.frames ? (s.results[s.selected!] ?? null) : null;
    setText(frameTitle, `#${s.selected} · ${sel.name}${timeText(sel, isVideo)}`);
    if (!result) {
      frameStats.replaceChildren(stat('Pose', s.run ? 'waiting for its turn…' : 'not localized', 'frame-role'));
      return;
    }
    const p = summarizePose(result.camToWorld);
    const c = translationOf(result.camToWorld);
    const names = result.database.map((d) => `#${d}`).join(', ');
    const role =
      result.role === 'keyframe-a'
        ? 'Keyframe A (world origin)'
        : result.role === 'keyframe-b'
          ? 'Keyframe B'
          : 'Query';
    const rows: Array<HTMLElement | null> = [
      stat('Role', role, 'frame-role'),
      stat('Centre (world)', formatVector(c), 'frame-centre'),
      stat('Rotation vs A', `${formatFixed(p.rotationDeg, 2)}°`),
      stat('Distance from A', formatFixed(p.translationNorm, 3)),
      result.role === 'query'
        ? stat(
            'Rays',
            `${result.degenerate ? 'DEGENERATE · ' : ''}max angle ${formatFixed(result.maxRayAngleDeg ?? Number.NaN, 1)}°, conditioning ${formatFixed(result.conditioning ?? Number.NaN, 3)}`,
            'frame-rays',
          )
        : stat('Database', names || '—'),
      result.role === 'query' ? stat('Matched against', names) : null,
    ];
    frameStats.replaceChildren(...rows.filter((r): r is HTMLElement => r !== null));
  };
  store.subscribe(render);
  render(store.get(), null);
  return element;
}
