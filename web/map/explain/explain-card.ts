/**
 * The map mode's "Why here?" card: the shared motion-averaging explainer (web/motion-explain) for the selected
 * query, its database views named by image, in the database's world and units. The view gives it the
 * explanation it computed from the results (the same one the 3D overlay draws); nothing re-runs.
 */
import { explainCard, type ExplainCard } from '../../motion-explain/explain-card.ts';
import type { ViewsExplanation } from '../../motion-explain/view-explanation.ts';
import type { MapActions } from '../controller.ts';
import type { MapModeState } from '../state.ts';

export interface MapExplainCard {
  element: HTMLElement;
  render(s: MapModeState, e: ViewsExplanation | null): void;
}

export function mapExplainCard(actions: MapActions): MapExplainCard {
  const card: ExplainCard = explainCard({
    heading: 'Why here? Motion averaging of the selected query',
    testId: 'map-explain-card',
    emptyText:
      'Select a localized query to see how its pose was averaged: click or tap its camera in the map, or its row ' +
      'below (Tab to a row, then the arrow keys step through the queries).',
    world: { frame: 'world = the database’s frame', units: 'the database’s units' },
    toggleLabel: 'Show rays in the map',
    onToggle: (on) => actions.setShowRays(on),
  });
  return {
    element: card.element,
    render(s, e) {
      card.setShowInScene(s.showRays);
      const r = s.selected === null ? null : s.results[s.selected];
      const subject =
        e && r
          ? `Query ${r.name}: localized against ${r.retrieved.length} database image` +
            `${r.retrieved.length === 1 ? '' : 's'} (${r.retrieved.map((d) => d.name).join(', ')}), ` +
            `${r.inliers === null ? 'plain averaging' : 'robust averaging'}.`
          : '';
      card.render(e, subject);
    },
  };
}
