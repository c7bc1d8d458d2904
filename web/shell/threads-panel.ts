/**
 * Settings → WASM threads: the thread setting (auto = measured, or a fixed count) and the calibration that
 * measures it: per thread count, the median time of one ViT-L block's Linear layers (196 tokens) in fp32 and int8,
 * which count is fastest, what the calibration cost; progress while it runs; "Re-run calibration".
 */
import { chooseThreads, q8SpeedUp, threadCandidates } from '../../src/worker/thread-choice.ts';
import type { ShellActions } from './actions.ts';
import type { ThreadsSetting } from './settings.ts';
import type { AppState, Store } from './state.ts';
import { h, setChildren, setText, show, uniqueId } from '../ui/dom.ts';

const plural = (n: number): string => `${n} thread${n === 1 ? '' : 's'}`;
const ms = (v: number): string => `${v < 10 ? v.toFixed(1) : v.toFixed(0)} ms`;

export function threadsPanel(store: Store<AppState>, actions: ShellActions): HTMLElement {
  const selectId = uniqueId('wasm-threads');
  const select = h('select', {
    id: selectId,
    onchange: () =>
      actions.updateSettings({
        wasmThreads: (select.value === 'auto' ? 'auto' : Number(select.value)) as ThreadsSetting,
      }),
  });
  const rerun = h(
    'button',
    { type: 'button', class: 'small', onclick: () => actions.rerunCalibration() },
    'Re-run calibration',
  );
  const bar = h('progress', { max: 1, 'aria-label': 'Calibration progress' });
  const status = h('div', { role: 'status', 'aria-live': 'polite' });
  const table = h('table', { class: 'calibration-table' });
  const box = h('div', { class: 'hint', 'data-testid': 'calibration' }, status, bar, table, rerun);
  const element = h('div', { class: 'field' }, h('label', { for: selectId }, 'WASM threads'), select, box);

  let optionsFor = '';
  const render = (s: AppState, prev: AppState | null): void => {
    const caps = s.capabilities;
    const { result, running, error } = s.calibration;
    const setting = s.settings.wasmThreads;
    const counts = threadCandidates(caps?.crossOriginIsolated ?? false, caps?.hardwareConcurrency);
    if (typeof setting === 'number' && !counts.includes(setting)) counts.push(setting);
    const best = result ? chooseThreads(result.timings, 'fp32') : null;
    const signature = `${counts.join(',')}|${best}`;
    if (signature !== optionsFor) {
      optionsFor = signature;
      setChildren(
        select,
        h('option', { value: 'auto' }, best === null ? 'Auto (measured; rule until then)' : `Auto (measured: ${best})`),
        ...counts.sort((a, b) => a - b).map((n) => h('option', { value: String(n) }, plural(n))),
      );
    }
    select.value = String(setting);
    if (s.calibration === prev?.calibration && caps === prev?.capabilities) return;

    show(bar, running !== null);
    rerun.disabled = running !== null;
    if (running) {
      bar.max = running.total;
      bar.value = running.done;
      setText(status, `Measuring WASM threads (${running.done} of ${running.total}): ${running.message}`);
    } else if (result) {
      const q8Best = chooseThreads(result.timings, 'q8');
      const gain = best !== null ? q8SpeedUp(result.timings, best) : null;
      setText(
        status,
        `Measured on this device (one ViT-L block's Linear layers, 196 tokens, median of 3): fastest ${best === null ? '–' : plural(best)} in fp32, ${q8Best === null ? '–' : plural(q8Best)} in int8${gain === null ? '' : `; int8 ${gain.toFixed(1)}x faster than fp32`}. The calibration took ${(result.costMs / 1000).toFixed(1)} s${result.measuredAt ? ` (${result.measuredAt.slice(0, 10)})` : ''}.`,
      );
    } else {
      setText(
        status,
        error ? `Calibration failed: ${error}. The rule is used (every core up to 4).` : 'Not measured yet.',
      );
    }
    const rows = running?.timings ?? result?.timings ?? [];
    show(table, rows.length > 0);
    setChildren(
      table,
      h(
        'tr',
        {},
        h('th', {}, 'WASM threads'),
        h('th', {}, 'fp32 per pass'),
        h('th', {}, 'int8 per pass'),
        h('th', {}, 'ORT used'),
      ),
      ...rows.map((t) =>
        h(
          'tr',
          {},
          h('td', {}, String(t.threads)),
          h('td', { class: 'mono' }, ms(t.fp32Ms)),
          h('td', { class: 'mono' }, ms(t.q8Ms)),
          h('td', {}, t.ortThreads === t.threads ? plural(t.ortThreads) : `${plural(t.ortThreads)} (not honoured)`),
        ),
      ),
    );
  };
  store.subscribe(render);
  render(store.get(), null);
  return element;
}
