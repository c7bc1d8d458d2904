import { describe, expect, it } from 'vitest';
import { DEFAULT_SETTINGS } from '../../../web/shell/settings.ts';
import { createStore, initialState, withMessage, withoutTopic } from '../../../web/shell/state.ts';

describe('app state store', () => {
  it('notifies listeners with the new and previous state; unsubscribe stops it', () => {
    const store = createStore({ n: 0, label: 'a' });
    const seen: Array<[number, number]> = [];
    const off = store.subscribe((s, prev) => seen.push([s.n, prev.n]));
    store.set({ n: 1 });
    store.set((s) => ({ n: s.n + 1 }));
    off();
    store.set({ n: 9 });
    expect(seen).toEqual([
      [1, 0],
      [2, 1],
    ]);
    expect(store.get()).toEqual({ n: 9, label: 'a' });
  });

  it('the shared state starts with no model, no messages, no calibration, and the given settings', () => {
    const s = initialState(DEFAULT_SETTINGS);
    expect(s).toEqual({
      capabilities: null,
      settings: DEFAULT_SETTINGS,
      model: { loaded: null, loading: null },
      messages: [],
      cache: null,
      calibration: { result: null, running: null, error: null },
      tokenCaches: null,
    });
  });

  it('messages: one per topic, newest last', () => {
    let m = withMessage([], 'error', 'image-0', 'a');
    m = withMessage(m, 'info', 'model', 'b');
    m = withMessage(m, 'error', 'image-0', 'c');
    expect(m.map((x) => [x.topic, x.text])).toEqual([
      ['model', 'b'],
      ['image-0', 'c'],
    ]);
    expect(withoutTopic(m, 'model').map((x) => x.text)).toEqual(['c']);
    expect(withoutTopic(m, 'none')).toBe(m);
  });
});
