/**
 * The video mode's "Why here?" card: the shared motion-averaging explainer (web/motion-explain) for the selected
 * frame, its database views named by role (keyframe A, keyframe B, previous frame), in keyframe A's world.
 * Re-renders from the store when the selection or the results change; nothing re-runs.
 */
import type { Store } from '../../shell/state.ts';
import { explainCard as motionExplainCard } from '../../motion-explain/explain-card.ts';
import type { VideoActions } from '../controller.ts';
import { explainFrame } from '../explain/frame-explanation.ts';
import type { VideoModeState } from '../state.ts';

export function explainCard(store: Store<VideoModeState>, actions: VideoActions): HTMLElement {
  const card = motionExplainCard({
    heading: 'Why here? Motion averaging of the selected frame',
    testId: 'explain-card',
    emptyText: 'Select a localized frame (not a keyframe) to see how its pose was averaged.',
    world: { frame: 'world = keyframe A’s camera', units: 'units of the keyframe baseline' },
    toggleLabel: 'Show rays in 3D',
    onToggle: (on) => actions.setShowMotion(on),
  });
  const render = (s: VideoModeState, prev: VideoModeState | null): void => {
    card.setShowInScene(s.showMotion);
    if (prev && s.selected === prev.selected && s.results === prev.results && s.setup === prev.setup) return;
    card.render(s.setup && s.selected !== null ? explainFrame(s.results, s.setup.keyframes, s.selected) : null);
  };
  store.subscribe(render);
  render(store.get(), null);
  return card.element;
}
