/**
 * The map mode's database token caches in the model card, next to the weights cache: one line per database
 * and model (resolution, dtype, backend, images, size) with a Remove button, a Clear-all button, and where
 * they live (the OPFS folder reloc3r-tokens) or why nothing persists here.
 */
import type { ShellActions } from './actions.ts';
import type { AppState, Store } from './state.ts';
import { formatMiB } from '../ui/format.ts';
import { h, setChildren, setText } from '../ui/dom.ts';

export function tokenCachePanel(store: Store<AppState>, actions: Pick<ShellActions, 'removeTokenCache'>): HTMLElement {
  const list = h('ul', { class: 'cache-list', 'aria-label': 'Token caches' });
  const summary = h('div', { class: 'hint', 'data-testid': 'token-cache-size' });
  const clearAll = h(
    'button',
    { type: 'button', class: 'small', onclick: () => actions.removeTokenCache() },
    'Clear all token caches',
  );
  const box = h('div', { class: 'cache' }, h('h3', {}, 'Token caches (map mode)'), list, summary, clearAll);

  const render = (s: AppState, prev: AppState | null): void => {
    const t = s.tokenCaches;
    if (prev && t === prev.tokenCaches) return;
    setChildren(
      list,
      ...(t?.entries ?? []).map((e) =>
        h(
          'li',
          { 'data-testid': 'token-cache-entry' },
          h(
            'span',
            {},
            h('strong', {}, e.database),
            ` ${e.model} · ${e.resolution} · ${e.dtype} · ${e.backend.toUpperCase()}: ${e.images} image${e.images === 1 ? '' : 's'}, ${formatMiB(e.bytes)}`,
          ),
          h(
            'button',
            {
              type: 'button',
              class: 'small',
              'aria-label': `Remove the token cache of ${e.database} (${e.model}, ${e.resolution})`,
              onclick: () => actions.removeTokenCache(e.id),
            },
            'Remove',
          ),
        ),
      ),
    );
    clearAll.disabled = !t || t.entries.length === 0;
    if (!t) setText(summary, 'Reading the token caches…');
    else if (t.location === 'memory') setText(summary, `Not persisted here: ${t.reason ?? 'no writable storage'}.`);
    else if (t.entries.length === 0)
      setText(
        summary,
        'None yet: the map mode keeps each database’s encoder tokens here, so a reload does not encode it again.',
      );
    else {
      const total = t.entries.reduce((a, e) => a + e.bytes, 0);
      setText(
        summary,
        `Total ${formatMiB(total)} in the Origin Private File System (folder reloc3r-tokens); per image 0.57 MiB at 224, 2.25 MiB at 512×384 (float32 tokens).`,
      );
    }
  };
  store.subscribe(render);
  render(store.get(), null);
  return box;
}
