/**
 * The "Localize" card: keyframes A and B (default first and last frame; any two), the baseline (unit, or metres
 * typed in), sequential mode, resolution, Run / Cancel, per-frame progress with rate and ETA, and what runs the
 * network (backend, dtype, resolution).
 */
import { formatEta } from '../../ui/format.ts';
import type { AppState, Store } from '../../shell/state.ts';
import { resolutionPicker } from '../../ui/resolution-picker.ts';
import { h, setText, show, uniqueId } from '../../ui/dom.ts';
import type { VideoActions } from '../controller.ts';
import { effectiveKeyframes, parseBaseline, type VideoModeState } from '../state.ts';

function keyframeSelect(label: string, id: string, onPick: (position: number) => void): HTMLSelectElement {
  const select = h('select', { id, 'aria-label': label });
  select.addEventListener('change', () => onPick(Number(select.value)));
  return select;
}

export function localizeCard(store: Store<VideoModeState>, app: Store<AppState>, actions: VideoActions): HTMLElement {
  const aId = uniqueId('keyframe-a');
  const bId = uniqueId('keyframe-b');
  const selA = keyframeSelect('Keyframe A', aId, (p) => actions.setKeyframe('A', p));
  const selB = keyframeSelect('Keyframe B', bId, (p) => actions.setKeyframe('B', p));
  const useSelectedA = h(
    'button',
    { type: 'button', class: 'small', onclick: () => pickSelected('A') },
    'Selected frame → A',
  );
  const useSelectedB = h(
    'button',
    { type: 'button', class: 'small', onclick: () => pickSelected('B') },
    'Selected frame → B',
  );
  function pickSelected(which: 'A' | 'B'): void {
    const p = store.get().selected;
    if (p !== null) actions.setKeyframe(which, p);
  }
  const keyframes = h(
    'div',
    { class: 'keyframes' },
    h(
      'div',
      { class: 'field' },
      h('label', { for: aId }, h('span', { class: 'kf-badge a', 'aria-hidden': 'true' }, 'A'), ' Keyframe A (world)'),
      selA,
      useSelectedA,
    ),
    h(
      'div',
      { class: 'field' },
      h('label', { for: bId }, h('span', { class: 'kf-badge b', 'aria-hidden': 'true' }, 'B'), ' Keyframe B'),
      selB,
      useSelectedB,
    ),
  );

  const baseName = uniqueId('baseline');
  const unitRadio = h('input', { type: 'radio', name: baseName, value: 'unit' });
  const metresRadio = h('input', { type: 'radio', name: baseName, value: 'metres' });
  const metresInput = h('input', {
    type: 'number',
    min: '0',
    step: 'any',
    placeholder: '0.5',
    class: 'num',
    'aria-label': 'Baseline in metres',
  });
  const applyBaseline = (): void =>
    actions.setBaseline(metresRadio.checked ? { mode: 'metres', text: metresInput.value } : { mode: 'unit' });
  unitRadio.addEventListener('change', applyBaseline);
  metresRadio.addEventListener('change', () => {
    applyBaseline();
    metresInput.focus();
  });
  metresInput.addEventListener('input', () => {
    metresRadio.checked = true;
    applyBaseline();
  });
  const baseline = h(
    'fieldset',
    { class: 'plain baseline' },
    h('legend', {}, 'Baseline A–B'),
    h('label', { class: 'opt' }, unitRadio, h('span', {}, 'Unit (no metric scale)')),
    h('label', { class: 'opt' }, metresRadio, h('span', {}, 'Metres:')),
    metresInput,
  );

  const seq = h('input', { type: 'checkbox', onchange: () => actions.setSequential(seq.checked) });
  const seqLabel = h(
    'label',
    { class: 'check' },
    seq,
    h(
      'span',
      {},
      'Sequential mode',
      h(
        'small',
        { class: 'hint block' },
        'also match each frame against the previous one (the reference demo’s seq mode)',
      ),
    ),
  );

  const resolution = resolutionPicker((r) => actions.setResolution(r));

  const runButton = h(
    'button',
    { type: 'button', class: 'primary big', onclick: () => actions.run() },
    'Localize frames',
  );
  const cancelButton = h('button', { type: 'button', onclick: () => actions.cancel() }, 'Cancel localization');
  const progress = h('progress', { max: 100, value: 0, 'aria-label': 'Localization progress' });
  const status = h('div', {
    class: 'run-status',
    role: 'status',
    'aria-live': 'polite',
    'data-testid': 'localize-status',
  });
  const numbers = h('div', { class: 'progress-text mono', 'data-testid': 'localize-progress' });
  const runtime = h('p', { class: 'hint', 'data-testid': 'localize-runtime' });
  const hint = h('p', { class: 'hint' });

  const section = h(
    'section',
    { class: 'card', 'aria-labelledby': 'localize-heading' },
    h('h2', { id: 'localize-heading' }, 'Localize'),
    keyframes,
    baseline,
    seqLabel,
    h('div', { class: 'row run-row' }, resolution.element, h('div', { class: 'run-buttons' }, runButton, cancelButton)),
    progress,
    status,
    numbers,
    runtime,
    hint,
  );

  let optionsFor: unknown = null;
  const render = (): void => {
    const s = store.get();
    const a = app.get();
    if (optionsFor !== s.frames) {
      optionsFor = s.frames;
      for (const sel of [selA, selB]) {
        sel.replaceChildren(
          ...s.frames.map((f) =>
            h(
              'option',
              { value: String(f.position), title: f.name },
              `#${f.position} · ${f.name.replace(/\.[^.]*$/, '')}`,
            ),
          ),
        );
      }
    }
    const kf = effectiveKeyframes(s);
    if (kf) {
      selA.value = String(kf[0]);
      selB.value = String(kf[1]);
    }
    const running = s.run !== null;
    const haveFrames = kf !== null && s.loading === null;
    for (const el of [selA, selB, unitRadio, metresRadio, metresInput, seq]) el.disabled = running || !haveFrames;
    useSelectedA.disabled = useSelectedB.disabled = running || !haveFrames || s.selected === null;
    unitRadio.checked = s.baseline.mode === 'unit';
    metresRadio.checked = s.baseline.mode === 'metres';
    if (s.baseline.mode === 'metres' && document.activeElement !== metresInput) metresInput.value = s.baseline.text;
    const baselineOk = !('error' in parseBaseline(s.baseline));
    metresInput.setCustomValidity(baselineOk ? '' : 'a distance in metres > 0');
    seq.checked = s.sequential;
    resolution.render(a.settings.resolution, running);
    const haveModel = a.model.loaded !== null || a.model.loading !== null;
    runButton.disabled = running || !haveFrames || !haveModel || !baselineOk;
    show(cancelButton, running);
    cancelButton.disabled = s.run?.status === 'cancelling';

    const run = s.run;
    if (run) {
      progress.value = run.total ? (100 * run.done) / run.total : 0;
      progress.setAttribute('aria-valuetext', `${run.done} of ${run.total} frames`);
      setText(status, run.stageText);
      const fps = run.done > 0 && run.elapsedMs > 0 ? `${(run.done / (run.elapsedMs / 1000)).toFixed(2)} frames/s` : '';
      setText(
        numbers,
        `${run.done} / ${run.total} frames${fps ? ` · ${fps}` : ''}${run.etaMs !== null ? ` · ETA ${formatEta(run.etaMs / 1000)}` : ''}`,
      );
    } else if (s.outcome) {
      const o = s.outcome;
      const total = s.setup?.frames.length ?? 0;
      progress.value = total ? (100 * o.localized) / total : 0;
      progress.setAttribute('aria-valuetext', `${o.localized} of ${total} frames`);
      const secs = o.elapsedMs / 1000;
      setText(
        status,
        o.status === 'done'
          ? `Done: ${o.localized} frames in ${secs.toFixed(1)} s`
          : o.status === 'cancelled'
            ? `Cancelled after ${o.localized} of ${total} frames`
            : `Failed after ${o.localized} of ${total} frames`,
      );
      setText(numbers, o.status === 'done' && secs > 0 ? `${(o.localized / secs).toFixed(2)} frames/s` : '');
    } else {
      progress.value = 0;
      progress.removeAttribute('aria-valuetext');
      setText(status, '');
      setText(numbers, '');
    }
    status.classList.toggle('active', running);
    show(progress, run !== null || s.outcome !== null);

    const L = a.model.loaded;
    setText(
      runtime,
      L
        ? `Runs ${L.label} on ${L.backend === 'webgpu' ? 'WebGPU' : `WASM (${L.ortWasmThreads ?? L.wasmThreads} thread${(L.ortWasmThreads ?? L.wasmThreads) === 1 ? '' : 's'})`}, ${L.dtype}, ${a.settings.resolution} mode`
        : '',
    );
    setText(
      hint,
      !haveModel ? 'Load a model first (above).' : !s.source ? 'Add a video or a set of photos of a static scene.' : '',
    );
  };
  store.subscribe(render);
  app.subscribe((st, prev) => {
    if (st.model !== prev.model || st.settings !== prev.settings) render();
  });
  render();
  return section;
}
