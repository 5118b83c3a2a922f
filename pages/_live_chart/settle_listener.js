// crashdash: reruns its fragment when the live chart named in `data.chart` settles (the chart dispatches the
// window event "crashdash-live-settled" once its latest setting is stored and no key or drag followed for a moment).
// The page's smaller figures live in that fragment, so they are redrawn once per gesture, not on every answer.
const EVENT = "crashdash-live-settled";

export default function (component) {
  const { data, parentElement, setTriggerValue } = component;
  if (parentElement.__crashdashSettle) window.removeEventListener(EVENT, parentElement.__crashdashSettle);
  const handler = (ev) => {
    if (ev.detail === data.chart) setTriggerValue("settled", ev.detail);
  };
  parentElement.__crashdashSettle = handler;
  window.addEventListener(EVENT, handler);
  return () => window.removeEventListener(EVENT, handler);
}
