/** The top bar: title, and what runs the network right now (backend, dtype) or why nothing is loaded. */
import type { AppState, Store } from './state.ts';
import { h, setText } from '../ui/dom.ts';

export function header(store: Store<AppState>): HTMLElement {
  const badge = h('span', { class: 'badge-runtime', 'data-testid': 'runtime-badge' });
  const el = h(
    'header',
    { class: 'topbar' },
    h(
      'div',
      { class: 'brand' },
      h('h1', {}, 'Reloc3r'),
      h('span', { class: 'tagline' }, 'Relative camera pose from two photos, in your browser'),
    ),
    h('div', { class: 'topbar-right' }, badge, h('span', { class: 'privacy' }, 'Photos never leave this device')),
  );
  const render = (s: AppState): void => {
    const L = s.model.loaded;
    if (L) {
      const threads = L.ortWasmThreads ?? L.wasmThreads;
      const wasm = `WASM · ${threads} thread${threads === 1 ? '' : 's'}`;
      setText(badge, `${L.label} · ${L.backend === 'webgpu' ? 'WebGPU' : wasm} · ${L.dtype}`);
      badge.className = 'badge-runtime ok';
      badge.title = L.fallbackReason ?? '';
    } else {
      setText(badge, s.model.loading ? 'Loading model…' : 'No model loaded');
      badge.className = 'badge-runtime';
      badge.title = '';
    }
  };
  store.subscribe(render);
  render(store.get());
  return el;
}
