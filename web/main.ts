// App entry. The pair and video modes mount here (see issues 5 and 6).
const app = document.getElementById('app');
if (app) app.dataset.ready = 'true';
