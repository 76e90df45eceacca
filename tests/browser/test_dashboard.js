/* The dashboard in Debian's chromium (playwright-core) against a real rotord.
 *
 *   node tests/browser/test_dashboard.js BUILD_DIR [SCREENSHOT.png]
 *
 * Starts BUILD_DIR/rotord on a free loopback port with a token file and a
 * temporary data directory, then checks, in a fresh browser profile:
 *   1. without a token the job list is refused and the token field is marked;
 *   2. the token is entered once and survives a reload (sessionStorage);
 *   3. an invalid G is reported with its JSON pointer and the field marked;
 *   4. the paper's pitching case submitted from the form becomes successful,
 *      followed over SSE (/events read through fetch, with the token);
 *   5. the orbit and spectrum charts are drawn with data and labelled axes;
 *   6. a bifurcation (points by regime) and a Campbell diagram are drawn;
 *      the form builds an unbalance response (speed sweep, output nodes, no
 *      rub) whose Bode chart (per node), phase and CSV tables are shown;
 *   7. a running job is cancelled from the job list;
 *   8. a job opens from its link (#job=ID): the clearance circle of the
 *      rubbing disk, the legend outside the data, the model drawing;
 *   9. downloads: JSON, CSV (the daemon's table), PNG of a chart;
 *  10. failed sweep points marked at their value, counted, with reasons;
 *  11. the waterfall heat map, Campbell's damping ratio and extra lines;
 *  12. two runs ticked and compared (overlaid orbit and spectrum);
 *  13. the job list pages through all jobs; the search;
 *  14. the form follows a two-shaft preset's model (page.route);
 * and saves screenshots of the paper case's plots, the comparison and the
 * two-shaft form (out/dashboard*.png).  Prints one line per check and "N passed, N failed".
 */
'use strict';

const { spawn } = require('child_process');
const fs = require('fs');
const os = require('os');
const path = require('path');
const { chromium } = require('playwright-core');

const build = path.resolve(process.argv[2] || 'build');
const shot = path.resolve(process.argv[3] || 'out/dashboard.png');
const TOKEN = 'browser-' + Math.random().toString(36).slice(2);
const CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--no-first-run'];

let passed = 0, failed = 0;
const short8 = id => id.slice(0, 8);
// A two-shaft model in the shape of the coming several-shaft core (served
// by page.route: today's daemon has the paper preset only).
const TWIN = {
  shafts: { lp: { E: 2.1e11, rho: 7800, z0: 0, speed_ratio: 1, elements: Array(6).fill({ L: 0.1, R: 0.015 }) },
            hp: { E: 2.1e11, rho: 7800, z0: 0.15, speed_ratio: 1.5, elements: Array(4).fill({ L: 0.08, R: 0.03, r: 0.02 }) } },
  disks: { lpd: { shaft: 'lp', node: 3, m: 10, Id: 0.02, Ip: 0.04, rub: { delta: 5e-5, k_o: 1e7, mu: 0.1, stator: 'rest' } },
           hpd: { shaft: 'hp', node: 3, m: 8, Id: 0.03, Ip: 0.05 } },
  bearings: { b1: { shaft: 'lp', node: 1, type: 'linear', kxx: 1e7, kyy: 1e7 },
              b2: { shaft: 'lp', node: 7, type: 'linear', kxx: 1e7, kyy: 1e7 },
              b3: { between: [{ shaft: 'lp', node: 5 }, { shaft: 'hp', node: 4 }], type: 'linear', kxx: 1e7, kyy: 1e7 } },
  damping: { zeta1: 0.02, zeta2: 0.02 }, g: 9.81 };
function check(name, cond, detail) {
  if (cond) { passed++; console.log('PASS ' + name); } else { failed++; console.log('FAIL ' + name + (detail ? ': ' + detail : '')); }
  return cond;
}

/* rotord on 127.0.0.1:0; resolves to {proc, url} once it logs its port. */
function startDaemon(tmp) {
  const tokens = path.join(tmp, 'tokens');
  fs.writeFileSync(tokens, TOKEN + '\n');
  const proc = spawn(path.join(build, 'rotord'), ['--listen', '127.0.0.1:0', '--data', path.join(tmp, 'data'),
    '--workers', '2', '--token-file', tokens], { stdio: ['ignore', 'ignore', 'pipe'] });
  return new Promise((resolve, reject) => {
    let log = '';
    const timer = setTimeout(() => reject(new Error('rotord did not start:\n' + log)), 10000);
    proc.stderr.on('data', chunk => {
      log += chunk;
      const m = /listening on (http:\/\/[0-9.]+:\d+)/.exec(log);
      if (m) { clearTimeout(timer); resolve({ proc, url: m[1] }); }
    });
    proc.on('exit', code => reject(new Error(`rotord exited (${code}):\n${log}`)));
  });
}

async function main() {
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'rotord-browser-'));
  const { proc, url } = await startDaemon(tmp);
  const context = await chromium.launchPersistentContext(path.join(tmp, 'profile'), {
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium', headless: true, args: CHROMIUM_ARGS,
    viewport: { width: 1280, height: 1100 },
  });
  const pageErrors = [];
  try {
    const page = context.pages()[0] || await context.newPage();
    const eventStreams = [];
    page.on('pageerror', e => pageErrors.push(String(e)));
    // Answers of 400 and 401 are part of the test; any other console error counts.
    // and 404 for GET /v1/presets on a daemon without it (the dashboard falls back).
    page.on('console', m => {
      const url = (m.location() || {}).url || '';
      if (m.type() === 'error' && !/status of 40[01]/.test(m.text()) &&
          !(/status of 404/.test(m.text()) && url.endsWith('/v1/presets'))) pageErrors.push(m.text() + ' ' + url);
    });
    page.on('request', r => { if (r.url().endsWith('/events')) eventStreams.push(r.headers().authorization || ''); });

    await page.goto(url + '/');
    await page.waitForSelector('#token.invalid', { timeout: 5000 }).catch(() => null);
    check('without a token the job list is refused (401) and the token field marked',
      await page.$eval('#token', e => e.classList.contains('invalid')));

    await page.fill('#token', TOKEN);
    await page.click('#token-form button');
    await page.reload();
    check('the token is kept in sessionStorage across a reload',
      await page.inputValue('#token') === TOKEN &&
      await page.evaluate(() => sessionStorage.getItem('rotord-token')) === TOKEN);
    await page.waitForSelector('#health.up', { timeout: 5000 });

    await page.fill('input[name=G]', '-1');
    await page.click('#submit');
    await page.waitForSelector('#form-message.error', { timeout: 5000 });
    const message = await page.textContent('#form-message');
    check('an invalid G is reported with its pointer and the field marked',
      /\/G: /.test(message) && await page.$eval('input[name=G]', e => e.classList.contains('invalid')), message);

    // The paper's pitching case: response, 2400 rad/s, pitch, G = 5, rub on both disks.
    await page.selectOption('select[name=analysis]', 'response');
    await page.fill('input[name=speed]', '2400');
    await page.selectOption('select[name=attitude]', 'pitch');
    await page.fill('input[name=G]', '5');
    await page.check('input[name="rub.disk1"]');
    await page.check('input[name="rub.disk2"]');
    const request = JSON.parse(await page.textContent('#request-json'));
    check('the form builds the paper request', JSON.stringify(request) ===
      JSON.stringify({ analysis: 'response', speed: 2400, attitude: 'pitch', G: 5, rub: { disk1: true, disk2: true } }),
      JSON.stringify(request));
    const t0 = Date.now();
    await page.click('#submit');
    const row = await page.waitForSelector('#jobs tr[data-status=successful]', { timeout: 30000 });
    const seconds = (Date.now() - t0) / 1000;
    check('the job becomes successful in the job list', !!row);
    check('the job was followed over SSE with the bearer token',
      eventStreams.length > 0 && eventStreams.every(a => a === 'Bearer ' + TOKEN), JSON.stringify(eventStreams));

    await page.waitForSelector('#plots svg[data-kind=spectrum]', { timeout: 10000 });
    const charts = await page.$$eval('#plots svg', svgs => svgs.map(s => ({
      kind: s.dataset.kind, points: Number(s.dataset.points), paths: s.querySelectorAll('path.series').length,
      pathLength: [...s.querySelectorAll('path.series')].reduce((n, p) => n + p.getAttribute('d').length, 0),
      labels: [...s.querySelectorAll('text')].map(t => t.textContent),
    })));
    const byKind = Object.fromEntries(charts.map(c => [c.kind, c]));
    const orbit = byKind.orbit, spectrum = byKind.spectrum;
    check('the orbit chart is drawn with data (> 500 points) and labelled in µm',
      orbit && orbit.points > 500 && orbit.paths === 1 && orbit.pathLength > 5000 &&
      orbit.labels.includes('x (µm)') && orbit.labels.includes('y (µm)'), JSON.stringify(orbit && orbit.points));
    check('the spectrum chart is drawn with data over an order axis',
      spectrum && spectrum.points > 100 && spectrum.paths === 2 &&
      spectrum.labels.some(l => /^order \(multiples of f = 381\.97 Hz\)$/.test(l)) &&
      spectrum.labels.includes('amplitude (µm)'), JSON.stringify(spectrum && spectrum.labels.slice(-6)));

    const respSummary = await page.textContent('#result-summary');
    check('the summary gives each bearing\'s largest load',
      /bearing1 load max [0-9.]+ N/.test(respSummary) && /bearing2 load max [0-9.]+ N/.test(respSummary), respSummary);

    fs.mkdirSync(path.dirname(shot), { recursive: true });
    await page.screenshot({ path: shot, fullPage: true });
    console.log(`submit -> successful -> plotted in ${seconds.toFixed(2)} s; screenshot ${shot}`);

    // A bifurcation (fast solver settings) and a Campbell diagram.
    await page.selectOption('select[name=analysis]', 'bifurcation');
    check('a sweep greys out the swept field', await page.isDisabled('input[name=speed]'));
    await page.click('details[data-for] > summary');
    await page.fill('input[name="solver.transient_revs"]', '20');
    await page.fill('input[name="solver.record_revs"]', '16');
    await page.fill('input[name="solver.steps_per_rev"]', '64');
    await page.click('#submit');
    const bif = await page.waitForSelector('#plots svg[data-kind=bifurcation]', { timeout: 30000 });
    const bifPoints = Number(await bif.getAttribute('data-points'));
    const bifSeries = await bif.$$eval('g.series', gs => gs.map(g => g.getAttribute('fill')));
    check('the bifurcation chart has its Poincaré points, one colour per regime',
      bifPoints === 26 * 16 && bifSeries.length >= 1 && new Set(bifSeries).size === bifSeries.length,
      `${bifPoints} points, colours ${bifSeries}`);
    await page.selectOption('select[name=analysis]', 'campbell');
    await page.fill('input[name="sweep.max_zeta"]', '0.9');
    const zReq = JSON.parse(await page.textContent('#request-json'));
    check('Campbell: the damping bound goes into the request as sweep.max_zeta',
      zReq.sweep && zReq.sweep.max_zeta === 0.9, JSON.stringify(zReq.sweep));
    await page.fill('input[name="sweep.max_zeta"]', '');
    const z0Req = JSON.parse(await page.textContent('#request-json'));
    check('blank: the default, left out', z0Req.sweep && !('max_zeta' in z0Req.sweep), JSON.stringify(z0Req.sweep));
    await page.click('#submit');
    const camp = await page.waitForSelector('#plots svg[data-kind=campbell]', { timeout: 30000 });
    const campText = await camp.$$eval('text', ts => ts.map(t => t.textContent));
    check('the Campbell chart has the modes, the 1x line and the critical speeds',
      Number(await camp.getAttribute('data-series')) === 13 && campText.includes('1x (f = Ω)') &&
      ['579', '1715', '2915'].every(c => campText.includes(c)), campText.slice(-8).join('|'));
    const campSummary = await page.textContent('#result-summary');
    check('the summary lists the critical speeds with their log decrements',
      /critical speeds 579\.?\d* \(δ [0-9.]+\), 1715\.?\d* \(δ [0-9.]+\), 2915\.?\d* \(δ [0-9.]+\) rad\/s/.test(campSummary), campSummary);
    const shapes = await page.$eval('#plots svg[data-kind=mode-shapes]', s => ({ series: s.dataset.series,
      legend: [...s.querySelectorAll('.legend-label')].map(t => t.textContent),
      groups: [...s.querySelectorAll('[data-group]')].map(g => g.dataset.group) }));
    check('with the mode shape at each critical speed (one curve per forward crossing, named by its speed, ' +
      'and its rings\' points)',
      shapes.series === '6' && shapes.legend.length === 4 && shapes.legend.slice(0, 3).every(l => / rad\/s$/.test(l)) &&
      ['579', '1715', '2915'].every((c, i) => shapes.legend[i].startsWith(c)) && shapes.legend[3] === 'rings, casings' &&
      ['shape-0', 'shape-1', 'shape-2', 'supports-0', 'supports-2'].every(g => shapes.groups.includes(g)),
      JSON.stringify(shapes));
    // With an operating range, each critical speed's separation margin (API 617, AF = 1/(2ζ)).
    await page.fill('input[name="output.operating_min"]', '800');
    await page.fill('input[name="output.operating_max"]', '1500');
    const opCamp = JSON.parse(await page.textContent('#request-json'));
    check('Campbell: the operating range goes into output.operating_speeds',
      JSON.stringify(opCamp.output) === JSON.stringify({ operating_speeds: [800, 1500] }), JSON.stringify(opCamp));
    await page.click('#submit');
    await page.waitForFunction(() => document.querySelector('#result-summary').textContent.includes('API 617'), null, { timeout: 30000 });
    const smCamp = await page.textContent('#result-summary');
    check('the summary gives each critical speed\'s separation margin and API 617\'s requirement',
      /critical speeds 579\.?\d* \(δ [0-9.]+, margin [0-9.]+% \(API 617: [0-9.]+%\)\), 1715\.?\d* \(δ [0-9.]+, margin [0-9.]+% \(API 617: [0-9.]+%, not met\)\)/.test(smCamp), smCamp);
    await page.fill('input[name="output.operating_min"]', '');
    await page.fill('input[name="output.operating_max"]', '');

    // The unbalance response (Bode): Campbell's fields plus the output nodes, no rub, no solver.
    await page.selectOption('select[name=analysis]', 'unbalance_response');
    const visible = async sel => page.isVisible(sel);
    const ubForm = {
      sweep: await visible('input[name="sweep.from"]'), nodes: await visible('select[name="output.nodes"]'),
      attitude: await visible('select[name=attitude]'), G: await visible('input[name=G]'),
      speed: await visible('input[name=speed]'), rub: await visible('fieldset.rub'),
      solver: await visible('input[name="solver.transient_revs"]'), dof: await visible('select[name="sweep.dof"]'),
      path: await visible('input[name="sweep.path"]'), paramFixed: await page.isDisabled('select[name="sweep.param"]'),
      param: await page.inputValue('select[name="sweep.param"]'),
    };
    check('unbalance response: speed sweep (param fixed), output nodes, attitude and G; no speed, rub, solver or DOF',
      ubForm.sweep && ubForm.nodes && ubForm.attitude && ubForm.G && !ubForm.speed && !ubForm.rub && !ubForm.solver &&
      !ubForm.dof && !ubForm.path && ubForm.paramFixed && ubForm.param === 'speed', JSON.stringify(ubForm));
    await page.selectOption('select[name="output.nodes"]', ['disk1', 'bearing1']);
    await page.fill('input[name="sweep.from"]', '300');
    await page.fill('input[name="sweep.to"]', '900');
    await page.fill('input[name="sweep.step"]', '300');
    const ubReq = JSON.parse(await page.textContent('#request-json'));
    check('the form builds the unbalance_response request', JSON.stringify(ubReq) === JSON.stringify({
      analysis: 'unbalance_response', attitude: 'pitch', G: 5, output: { nodes: ['disk1', 'bearing1'] },
      sweep: { param: 'speed', from: 300, to: 900, step: 300 } }), JSON.stringify(ubReq));
    await page.click('#submit');
    const bode = await page.waitForSelector('#plots svg[data-kind=unbalance_response]', { timeout: 30000 });
    const bodeInfo = await bode.evaluate(s => ({ series: s.dataset.series, points: s.dataset.points,
      paths: s.querySelectorAll('path.series').length, legend: [...s.querySelectorAll('.legend-label')].map(t => t.textContent),
      labels: [...s.querySelectorAll('text')].map(t => t.textContent) }));
    check('the unbalance response is drawn: semi-major axis over speed, one curve per node (log axis)',
      bodeInfo.series === '2' && bodeInfo.points === '6' && bodeInfo.paths === 2 &&
      bodeInfo.legend.join() === 'disk1 (shaft node 2),bearing1 (shaft node 1)' &&
      bodeInfo.labels.includes('orbit semi-major axis (µm)') && bodeInfo.labels.includes('speed Ω (rad/s)') &&
      bodeInfo.labels.some(l => /^Unbalance response: speed Ω swept 300…900 rad\/s \(3 points\) · pitch, G = 5$/.test(l)),
      JSON.stringify(bodeInfo));
    const bodeMarks = await bode.evaluate(s => [...s.querySelectorAll('circle.marker')].map(c => [Number(c.dataset.x), c.nextSibling.textContent]));
    check('the Bode plot marks each node\'s resonance peak between the speeds, with its amplification factor',
      bodeMarks.length === 2 && bodeMarks.every(([x, t]) => x % 300 !== 0 && /^AF [0-9.]+$/.test(t)), JSON.stringify(bodeMarks));
    check('with the phase of x beside it', await page.$eval('#plots svg[data-kind=unbalance-phase]',
      s => s.dataset.points === '6' && s.dataset.series === '2'));
    const ubCsv = await page.$$eval('#csv-table option', os => os.map(o => o.value).join(' '));
    const [ubDownload] = await Promise.all([page.waitForEvent('download'), page.click('#download-csv')]);
    const ubText = fs.readFileSync(await ubDownload.path()).toString().split('\n');
    check('its CSV tables: unbalance_response (the daemon\'s, one row per node and speed), failures, unbalance_peaks',
      ubCsv === 'unbalance_response failures unbalance_peaks' && ubText[0] === 'line,ratio,node,speed [rad/s],x_amp [m],x_phase [rad],' +
      'y_amp [m],y_phase [rad],major [m],minor [m],whirl_index' && ubText.length === 1 + 6 + 1 &&
      /^1x,1,disk1,300,/.test(ubText[1]) && /^1x,1,bearing1,900,/.test(ubText[6]), `${ubCsv} ${ubText.slice(0, 2)}`);
    const ubSummary = await page.textContent('#result-summary');
    await page.selectOption('#csv-table', 'unbalance_peaks');
    const [pkDownload] = await Promise.all([page.waitForEvent('download'), page.click('#download-csv')]);
    const pkText = fs.readFileSync(await pkDownload.path()).toString().split('\n');
    const pk = (pkText[1] || '').split(',');   // 1x,1,disk1,speed,amplitude,low,high,AF,refined
    const four = v => String(Number(Number(v).toPrecision(4)));
    check('the summary names each node\'s resonance peak, found between the speeds, with its amplification factor (the unbalance_peaks table\'s)',
      pkText[0] === 'line,ratio,node,speed [rad/s],amplitude [m],half_power_low [rad/s],half_power_high [rad/s],amplification_factor,refined,' +
        'separation_margin [%],required_separation_margin [%],meets_separation_margin' &&
      pk[2] === 'disk1' && pk[8] === 'true' && Number(pk[3]) % 300 !== 0 &&
      ubSummary.includes(`disk1 1x peak ${four(pk[4] * 1e6)} µm at ${four(pk[3])} rad/s, AF ${four(pk[7])}`),
      `${ubSummary} | ${pkText.slice(0, 2)}`);
    // With the operating range: each peak's separation margin and API 617's requirement.
    await page.fill('input[name="output.operating_min"]', '800');
    await page.fill('input[name="output.operating_max"]', '1500');
    const opReq = JSON.parse(await page.textContent('#request-json'));
    check('the operating range goes into output.operating_speeds',
      JSON.stringify(opReq.output) === JSON.stringify({ nodes: ['disk1', 'bearing1'], operating_speeds: [800, 1500] }), JSON.stringify(opReq));
    await page.click('#submit');
    await page.waitForFunction(() => document.querySelector('#result-summary').textContent.includes('API 617'), null, { timeout: 30000 });
    const smSummary = await page.textContent('#result-summary');
    check('the summary gives each peak\'s separation margin and the one API 617 needs',
      /disk1 1x peak [0-9.]+ µm at [0-9.]+ rad\/s, AF [0-9.]+, margin [0-9.]+% \(API 617: [0-9.]+%(, not met)?\)/.test(smSummary), smSummary);
    await page.fill('input[name="output.operating_min"]', '');
    await page.fill('input[name="output.operating_max"]', '');

    // The critical speed map: the support stiffness and the speeds, attitude and G; no speed, rub or solver.
    await page.selectOption('select[name=analysis]', 'critical_speed_map');
    const csmForm = {
      k: await visible('input[name="csm.from"]'), speedsTo: await visible('input[name="csm.speeds_to"]'),
      sweep: await visible('input[name="sweep.from"]'), attitude: await visible('select[name=attitude]'),
      speed: await visible('input[name=speed]'), rub: await visible('fieldset.rub'),
      solver: await visible('input[name="solver.transient_revs"]'),
    };
    check('critical speed map: the stiffness range and the speeds, attitude and G; no run speed, rub, solver or speed sweep',
      csmForm.k && csmForm.speedsTo && !csmForm.sweep && csmForm.attitude && !csmForm.speed && !csmForm.rub &&
      !csmForm.solver, JSON.stringify(csmForm));
    await page.selectOption('select[name=attitude]', 'none');
    await page.fill('input[name="csm.points"]', '6');
    const csmReq = JSON.parse(await page.textContent('#request-json'));
    check('the form builds the critical_speed_map request', JSON.stringify(csmReq) === JSON.stringify({
      analysis: 'critical_speed_map', attitude: 'none', G: 5,
      sweep: { from: 1e5, to: 1e10, points: 6, speeds: { from: 0, to: 3000, step: 50 } } }), JSON.stringify(csmReq));
    await page.click('#submit');
    const csm = await page.waitForSelector('#plots svg[data-kind=critical_speed_map]', { timeout: 30000 });
    const csmGet = p => page.evaluate(async ([p, token]) => (await fetch(p, { headers: { Authorization: 'Bearer ' + token } })).json(),
      [p, TOKEN]);
    const csmId = (await csmGet('/v1/jobs?limit=100')).jobs.find(j => j.analysis === 'critical_speed_map' && j.status === 'successful').id;
    const csmDoc = (await csmGet(`/v1/jobs/${csmId}/result`)).critical_speed_map;
    const csmInfo = await csm.evaluate(s => ({ series: Number(s.dataset.series),
      marks: [...s.querySelectorAll('circle.marker')].map(c => [Number(c.dataset.x), Number(c.dataset.y)]),
      groups: [...s.querySelectorAll('[data-group]')].map(g => g.dataset.group),
      labels: [...s.querySelectorAll('text')].map(t => t.textContent) }));
    check('the map is drawn: a curve per mode against k (log-log), the bearings\' kxx and kyy, a marker at each intersection',
      csmInfo.series === csmDoc.modes.length + 2 * csmDoc.support.length && csmDoc.modes.length >= 2 &&
      csmInfo.groups.includes('mode-0') && csmInfo.groups.includes('support-bearing1-kyy') &&
      JSON.stringify(csmInfo.marks) === JSON.stringify(csmDoc.intersections.map(x => [x.stiffness, x.speed])) &&
      csmInfo.labels.includes('support stiffness k (N/m)') && csmInfo.labels.includes('1.0e+10'),
      JSON.stringify(csmInfo).slice(0, 600));
    const csmSummary = await page.textContent('#result-summary');
    const m1 = csmDoc.intersections.filter(x => x.mode === 0).map(x => x.speed);
    check('the summary says where the first mode meets the bearings (the critical speeds they predict)',
      csmSummary.includes(`mode 1 meets the bearings at ${four(Math.min(...m1))}…${four(Math.max(...m1))} rad/s`), csmSummary);
    await page.uncheck('input[name="csm.synchronous"]');
    const restReq = JSON.parse(await page.textContent('#request-json'));
    check('unchecked, the map asks for the natural frequencies at rest', restReq.sweep.synchronous === false,
      JSON.stringify(restReq.sweep));
    await page.check('input[name="csm.synchronous"]');
    const csmCsv = await page.$$eval('#csv-table option', os => os.map(o => o.value).join(' '));
    check('its CSV tables: critical_speed_map, failures, support_intersections',
      csmCsv === 'critical_speed_map failures support_intersections', csmCsv);

    // The frequency response: the run speed, the frequencies, the force's DOF and the output nodes.
    await page.selectOption('select[name=analysis]', 'frequency_response');
    const frfForm = {
      speed: await visible('input[name=speed]'), from: await visible('input[name="sweep.from"]'),
      input: await visible('select[name="sweep.input"]'), nodes: await visible('select[name="output.nodes"]'),
      param: await visible('select[name="sweep.param"]'), rub: await visible('fieldset.rub'),
      solver: await visible('input[name="solver.transient_revs"]'),
    };
    check('frequency response: run speed, frequency range, force DOF and output nodes; no parameter choice, rub or solver',
      frfForm.speed && frfForm.from && frfForm.input && frfForm.nodes && !frfForm.param && !frfForm.rub && !frfForm.solver,
      JSON.stringify(frfForm));
    await page.fill('input[name=speed]', '1000');
    await page.fill('input[name="sweep.to"]', '2000');
    await page.fill('input[name="sweep.step"]', '100');
    await page.selectOption('select[name="sweep.input"]', 'disk2.y');
    await page.selectOption('select[name="output.nodes"]', ['disk1', 'disk2']);
    const frfReq = JSON.parse(await page.textContent('#request-json'));
    check('the form builds the frequency_response request', JSON.stringify(frfReq) === JSON.stringify({
      analysis: 'frequency_response', speed: 1000, attitude: 'none', G: 5, output: { nodes: ['disk1', 'disk2'] },
      sweep: { param: 'frequency', from: 0, to: 2000, step: 100, input: 'disk2.y' } }), JSON.stringify(frfReq));
    await page.click('#submit');
    const frf = await page.waitForSelector('#plots svg[data-kind=frequency_response]', { timeout: 30000 });
    const frfInfo = await frf.evaluate(s => ({ series: s.dataset.series, points: s.dataset.points,
      groups: [...s.querySelectorAll('[data-group]')].map(g => g.dataset.group),
      labels: [...s.querySelectorAll('text')].map(t => t.textContent) }));
    check('the receptances are drawn: x and y of each node against the frequency (log axis), with their phase',
      frfInfo.series === '4' && frfInfo.points === String(4 * 21) && frfInfo.groups.includes('disk2-y') &&
      frfInfo.labels.includes('receptance to a force at disk2.y (m/N)') &&
      frfInfo.labels.some(l => l.startsWith('Frequency response: frequency ω swept 0…2000 rad/s (21 points) · Ω = 1000 rad/s')) &&
      await page.$eval('#plots svg[data-kind=frequency-phase]', s => s.dataset.series === '4'), JSON.stringify(frfInfo).slice(0, 500));
    const frfMarks = await frf.evaluate(s => [...s.querySelectorAll('circle.marker')].map(c => [Number(c.dataset.x), c.nextSibling.textContent]));
    check('the receptances\' resonance peaks are marked between the frequencies, with their Q',
      frfMarks.length >= 2 && frfMarks.every(([x, t]) => x % 100 !== 0 && /^(Q [0-9.]+)?$/.test(t)) &&
      frfMarks.some(([, t]) => t !== ''), JSON.stringify(frfMarks));
    const frfCsv = await page.$$eval('#csv-table option', os => os.map(o => o.value).join(' '));
    check('its CSV tables: frequency_response, failures, frequency_peaks',
      frfCsv === 'frequency_response failures frequency_peaks', frfCsv);
    const frfSummary = await page.textContent('#result-summary');
    await page.selectOption('#csv-table', 'frequency_peaks');
    const [fpDownload] = await Promise.all([page.waitForEvent('download'), page.click('#download-csv')]);
    const fpText = fs.readFileSync(await fpDownload.path()).toString().split('\n');
    const fpRows = fpText.slice(1).filter(l => l).map(l => l.split(','));   // node,direction,frequency,amplitude,low,high,Q,refined
    const fp = fpRows.find(r => r[6] !== '') || [];
    const sig = v => String(Number(Number(v).toPrecision(4)));
    check('the summary names each receptance peak with its Q (the frequency_peaks table\'s)',
      fpText[0] === 'node,direction,frequency [rad/s],amplitude [m/N],half_power_low [rad/s],half_power_high [rad/s],amplification_factor,refined' &&
      fpRows.length === frfMarks.length && fp[7] === 'true' &&
      frfSummary.includes(`${fp[0]} ${fp[1]}/F peak `) && frfSummary.includes(`at ${sig(fp[2])} rad/s, Q ${sig(fp[6])}`),
      `${frfSummary} | ${fpText.slice(0, 3)}`);

    // Cancel a long sweep from the job list.
    await page.selectOption('select[name=analysis]', 'bifurcation');
    await page.fill('input[name="sweep.step"]', '2');
    await page.fill('input[name="solver.transient_revs"]', '300');
    await page.click('#submit');
    await page.click('#jobs tr:first-child button:text("cancel")', { timeout: 10000 });
    check('a running job is cancelled from the job list',
      !!await page.waitForSelector('#jobs tr:first-child[data-status=dismissed]', { timeout: 10000 }));

    // ---- the lab's additions -------------------------------------------
    const FAST = { transient_revs: 20, record_revs: 16, steps_per_rev: 64 };
    const call = (method, p, body) => page.evaluate(async ([method, p, body, token]) => {
      const res = await fetch(p, { method, headers: { Authorization: 'Bearer ' + token, 'Content-Type': 'application/json' },
        body: body ? JSON.stringify(body) : undefined });
      return res.json();
    }, [method, p, body, TOKEN]);
    const finished = async req => {
      const job = await call('POST', '/v1/jobs', req);
      for (let k = 0; k < 60; k++) {
        const j = await call('GET', `/v1/jobs/${job.id}?wait=5`);
        if (['successful', 'failed', 'dismissed'].includes(j.status)) return j.id;
      }
      throw new Error('job did not finish');
    };
    const shown = async id => page.waitForSelector(`#result-panel[data-job="${id}"]`, { timeout: 20000 });

    // clearance circle on the rubbing disk's orbit, legend outside the data
    await page.goto(url + '/');
    const paperId = (await call('GET', '/v1/jobs?limit=100')).jobs.find(j => j.analysis === 'response').id;
    await page.goto(url + '/#job=' + paperId);
    await shown(paperId);
    const orbitInfo = await page.$eval('#plots svg[data-kind=orbit]', svg => {
      const [L, T, pw] = svg.dataset.plot.split(' ').map(Number);
      const c = svg.querySelector('.clearance circle');
      const legend = svg.querySelector('g.legend').getBBox();
      return { r: c && Number(c.dataset.r), node: c && c.parentNode.dataset.node, legendLeft: legend.x, right: L + pw };
    });
    check('a job opens from its link (#job=ID) with the clearance circle of its rubbing disk (δ = 25 µm)',
      orbitInfo.node === 'disk1' && Math.abs(orbitInfo.r - 25) < 1e-9, JSON.stringify(orbitInfo));
    check('the legend is outside the data', orbitInfo.legendLeft >= orbitInfo.right, JSON.stringify(orbitInfo));
    check('the result has its model drawing (5 nodes, 2 disks, 2 bearings, 2 stators on)',
      await page.$eval('#plots svg[data-kind=model]', s => [s.dataset.nodes, s.dataset.disks, s.dataset.bearings,
        s.dataset.stators, s.querySelectorAll('.stator.on').length].join()) === '5,2,2,2,2');

    // downloads: JSON, CSV (the daemon's), PNG
    const download = async selector => {
      const [d] = await Promise.all([page.waitForEvent('download'), page.click(selector)]);
      return fs.readFileSync(await d.path());
    };
    await page.selectOption('#csv-table', 'rub');
    const csv = (await download('#download-csv')).toString();
    check('CSV download is the daemon\'s rub table', /^disk,contact_fraction,max_normal_force \[N\]\ndisk1,/.test(csv), csv.slice(0, 80));
    const json = JSON.parse((await download('#download-json')).toString());
    check('JSON download is the result document', json.schema === 'rotor-result/1' && json.orbit.length === 1);
    const png = await download('#plots figure:first-child figcaption button');
    check('PNG download of a chart', png.slice(0, 8).equals(Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a])) &&
      png.length > 5000, String(png.length));

    // failed sweep points: marked at their value, counted, with reasons
    const bifId = await finished({ analysis: 'bifurcation', attitude: 'pitch', G: 2, rub: { disk1: true, disk2: true },
      sweep: { param: 'speed', from: 500, to: 3000, step: 250 }, solver: Object.assign({ bound: 1.5e-4 }, FAST) });
    await page.goto(url + '/#job=' + bifId);
    await shown(bifId);
    const bifInfo = await page.$eval('#plots svg[data-kind=bifurcation]', s => ({
      failed: s.dataset.failed, values: [...s.querySelectorAll('.failed-point')].map(p => Number(p.dataset.value)),
      reasons: [...s.querySelectorAll('.failed-point title')].map(t => t.textContent),
      legend: [...s.querySelectorAll('.legend-label')].map(t => t.textContent) }));
    const table = await page.textContent('#failures table.failures');
    check('failed points are marked at their parameter value with their reason',
      bifInfo.values.join() === '1500,1750' && /^speed = 1500 rad\/s: diverged at t = [0-9.]+ s, whirl forward$/.test(bifInfo.reasons[0]),
      JSON.stringify(bifInfo));
    check('failed points are counted in the legend, the summary and the failures table',
      bifInfo.legend.includes('failed (2 of 11)') && /2 of 11 points failed/.test(await page.textContent('#result-summary')) &&
      /2 of 11 sweep points failed/.test(table) && /diverged at t = /.test(table), table.slice(0, 120));

    // waterfall heat map, Campbell damping ratio and the 0.5x / 2x lines
    const wfId = await finished({ analysis: 'waterfall', speed: 2400, attitude: 'yaw', rub: { disk1: true, disk2: true },
      sweep: { param: 'G', values: [2.5, 5, 7.5, 10] }, solver: FAST });
    await page.goto(url + '/#job=' + wfId);
    await shown(wfId);
    const wf = await page.$eval('#plots svg[data-kind=waterfall]', s => ({ rows: s.dataset.rows, cells: Number(s.dataset.points),
      title: s.querySelector('.title').textContent }));
    check('the waterfall is an order-by-G heat map titled with the swept G (not "G = 0")',
      wf.rows === '4' && wf.cells > 40 && /G swept 2\.5…10/.test(wf.title) && !/G = 0/.test(wf.title), JSON.stringify(wf));
    const campId = (await call('GET', '/v1/jobs?limit=100')).jobs.find(j => j.analysis === 'campbell' && j.status === 'successful').id;
    await page.goto(url + '/#job=' + campId);
    await shown(campId);
    const zeta = await page.$eval('#plots svg[data-kind=campbell-zeta]', s => Number(s.dataset.series));
    await page.check('#extra-lines');
    const lines = await page.$eval('#plots svg[data-kind=campbell]', s => [...s.querySelectorAll('.legend-label')].map(t => t.textContent));
    check('Campbell has the damping ratio of each mode beside it and optional 0.5x / 2x lines',
      zeta === 13 && lines.includes('0.5x (f = 0.5Ω)') && lines.includes('2x (f = 2Ω)'), `${zeta} ${lines}`);
    await page.uncheck('#extra-lines');

    // the paper rotor on cross-coupled bearings rising with speed: its
    // stability threshold marked on the damping ratio, its onset in the summary
    const xb = { type: 'linear', Nb: null, Kb: null, delta0: null, r_i: null, R_o: null, ring: null,
      speeds: [0, 3000], kxx: 2e7, kyy: 2e7, kxy: [0, 4e6], kyx: [0, -4e6], cxx: 2000, cyy: 2000 };
    const thrId = await finished({ analysis: 'campbell', sweep: { from: 0, to: 3000, step: 100 },
      model: { bearings: { bearing1: xb, bearing2: xb } } });
    const thr = (await call('GET', `/v1/jobs/${thrId}/result`)).campbell.stability_thresholds;
    await page.goto(url + '/#job=' + thrId);
    await shown(thrId);
    const zm = await page.$$eval('#plots svg[data-kind=campbell-zeta] .marker', ms => ms.map(m => Number(m.dataset.x)));
    const thrSummary = await page.textContent('#result-summary');
    check('a stability threshold is marked on the damping ratio and its onset is in the summary',
      thr.length === 1 && thr[0].onset && zm.length === 1 && zm[0] === thr[0].speed &&
      thrSummary.includes(`unstable above ${String(Number(thr[0].speed.toPrecision(4)))} rad/s`), `${JSON.stringify(thr)} ${zm} ${thrSummary}`);

    // linearised about the operating point: the form's box sends it, the
    // summary says so with the bearings' largest load there
    await page.goto(url + '/');
    await page.selectOption('select[name=analysis]', 'campbell');
    await page.check('input[name=linearisation]');
    const linReq = JSON.parse(await page.textContent('#request-json'));
    await page.uncheck('input[name=linearisation]');
    const linId = await finished({ analysis: 'campbell', attitude: 'pitch', G: 5, linearisation: 'loaded',
      sweep: { values: [500, 1500] } });
    const linOps = (await call('GET', `/v1/jobs/${linId}/result`)).campbell.operating_points;
    await page.goto(url + '/#job=' + linId);
    await shown(linId);
    const linSummary = await page.textContent('#result-summary');
    const linMax = Math.max(...linOps.flatMap(op => Object.values(op.bearing_loads).map(f => Math.hypot(f.x, f.y))));
    check('the form asks for the operating point and the summary gives its bearing loads',
      linReq.linearisation === 'loaded' &&
      linSummary.includes(`linearised about the operating point, bearing loads up to ${String(Number(linMax.toPrecision(4)))} N`),
      `${JSON.stringify(linReq)} ${linSummary}`);

    // compare two runs: tick them, press compare, one overlay per plot
    const a = await finished(Object.assign({}, { analysis: 'response', speed: 2400, attitude: 'pitch', G: 2.5,
      rub: { disk1: true, disk2: true }, solver: { transient_revs: 100, record_revs: 64, steps_per_rev: 128 } }));
    const b = await finished({ analysis: 'response', speed: 2400, attitude: 'pitch', G: 10,
      rub: { disk1: true, disk2: true }, solver: { transient_revs: 100, record_revs: 64, steps_per_rev: 128 } });
    await page.goto(url + '/');
    await page.waitForSelector(`#jobs tr[data-id="${a}"]`);
    await page.check(`#jobs tr[data-id="${a}"] input.pick`);
    await page.check(`#jobs tr[data-id="${b}"] input.pick`);
    await page.click('#compare');
    await page.waitForSelector(`#result-panel[data-job="${a},${b}"], #result-panel[data-job="${b},${a}"]`, { timeout: 20000 });
    const cmp = await page.$$eval('#plots svg', ss => ss.map(s => ({ kind: s.dataset.kind, series: Number(s.dataset.series),
      groups: [...new Set([...s.querySelectorAll('.series')].map(p => p.dataset.group))].length })));
    check('two runs are overlaid: orbit and spectrum, one series per run',
      cmp.length === 2 && cmp.every(c => c.series === 2 && c.groups === 2) && /#compare=/.test(await page.evaluate(() => location.hash)),
      JSON.stringify(cmp));
    await page.screenshot({ path: path.join(path.dirname(shot), 'dashboard-compare.png'), fullPage: true });

    // compare two bifurcations: one colour group per run, each run's failed points kept
    const bif2 = await finished({ analysis: 'bifurcation', attitude: 'pitch', G: 3, rub: { disk1: true, disk2: true },
      sweep: { param: 'speed', from: 500, to: 3000, step: 250 }, solver: FAST });
    await page.goto(url + '/#compare=' + bifId + ',' + bif2);
    await page.waitForSelector(`#result-panel[data-job="${bifId},${bif2}"]`, { timeout: 20000 });
    const bcmp = await page.$eval('#plots svg[data-kind=bifurcation]', s => ({
      title: s.querySelector('.title').textContent,
      groups: [...new Set([...s.querySelectorAll('.series')].map(p => p.dataset.group))].length,
      failed: s.querySelectorAll('.failed-point').length }));
    check('two bifurcations are overlaid: one group per run, the failed points kept',
      bcmp.groups === 2 && /comparison/.test(bcmp.title) && bcmp.failed === 2, JSON.stringify(bcmp));

    // all jobs, page by page, and the search
    for (let k = 0; k < 7; k++) await call('POST', '/v1/jobs', { analysis: 'campbell', sweep: { from: 0, to: 1000 + 10 * k, step: 500 } });
    const total = (await call('GET', '/v1/jobs?limit=1000')).jobs.length;
    await page.goto(url + '/?limit=4');
    await page.waitForSelector('#jobs tbody tr');
    const firstPage = await page.$$eval('#jobs tbody tr', t => t.length);
    const moreShown = await page.isVisible('#more-jobs');
    await page.click('#more-jobs');
    await page.waitForFunction(n => document.querySelectorAll('#jobs tbody tr').length === n, total, { timeout: 10000 });
    check(`the job list pages through all ${total} jobs (4 per page)`, firstPage === 4 && moreShown &&
      !await page.isVisible('#more-jobs'), `${firstPage} ${moreShown}`);
    await page.goto(url + '/?limit=4');
    await page.waitForSelector('#jobs tbody tr');
    await page.fill('#job-search', short8(bifId));
    await page.waitForFunction(() => document.querySelectorAll('#jobs tbody tr').length === 1, null, { timeout: 10000 });
    const found = await page.$eval('#jobs tbody tr', t => t.dataset.id);
    await page.fill('#job-search', 'waterfall successful');
    await page.waitForFunction(() => document.querySelectorAll('#jobs tbody tr').length === 1, null, { timeout: 10000 });
    check('the search finds a job by id prefix (beyond the first page) and by analysis and status',
      found === bifId && await page.$eval('#jobs tbody tr', t => t.dataset.id) === wfId, found);

    // presets and nodes from GET /v1/presets: a two-shaft model served by the test
    await page.route('**/v1/presets', r => r.fulfill({ contentType: 'application/json', body: JSON.stringify({ presets: [
      { name: 'paper', title: 'paper' }, { name: 'twin-test', title: 'two shafts' }] }) }));
    await page.route('**/v1/presets/twin-test', r => r.fulfill({ contentType: 'application/json', body: JSON.stringify(TWIN) }));
    await page.goto(url + '/');
    await page.waitForSelector('#preset option[value=twin-test]', { state: 'attached' });
    await page.selectOption('#preset', 'twin-test');
    await page.waitForSelector('#rub-boxes input[data-disk=hpd]');
    const twin = await page.evaluate(() => ({
      rub: [...document.querySelectorAll('#rub-boxes input')].map(b => `${b.dataset.disk}:${b.checked}:${b.disabled}`),
      nodes: [...document.querySelector('select[name="output.nodes"]').options].map(o => o.value),
      shafts: document.querySelector('#model-drawing svg').dataset.shafts,
      drawn: document.querySelector('#model-drawing svg').dataset.bearings,
      request: JSON.parse(document.getElementById('request-json').textContent) }));
    check('the form follows the preset\'s model: rub boxes, node names with shafts, the drawing of two shafts',
      twin.rub.join() === 'hpd:false:true,lpd:true:false' && twin.nodes.includes('hp.node3') && twin.nodes.includes('lp.node5') &&
      !twin.nodes.includes('disk1') && twin.shafts === '2' && twin.drawn === '3' && twin.request.preset === 'twin-test' &&
      JSON.stringify(twin.request.rub) === '{"hpd":false,"lpd":true}', JSON.stringify(twin));
    await page.screenshot({ path: path.join(path.dirname(shot), 'dashboard-model.png'),
      clip: await page.$eval('#submit-panel', e => { const r = e.getBoundingClientRect(); return { x: r.x, y: r.y, width: r.width, height: r.height }; }) });
    await page.unroute('**/v1/presets');
    await page.unroute('**/v1/presets/twin-test');

    // a regime map: a heat map of labels, hover text, a click runs the point
    const mapJob = await call('POST', '/v1/jobs', { analysis: 'regime_map', attitude: 'pitch',
      rub: { disk1: true, disk2: true }, solver: { transient_revs: 10, record_revs: 8, steps_per_rev: 64 },
      sweep: { x: { param: 'speed', values: [1200, 1800, 2400] }, y: { param: 'G', values: [0, 4] } } });
    for (let k = 0; k < 100 && (await call('GET', '/v1/jobs/' + mapJob.id)).status !== 'successful'; k++)
      await new Promise(res => setTimeout(res, 100));
    await page.goto(url + '/#job=' + mapJob.id);
    await shown(mapJob.id);
    const mapInfo = await page.$eval('#plots svg[data-kind=regime_map]', svg => ({
      cells: svg.querySelectorAll('rect.cell').length, legend: svg.querySelectorAll('g.legend text').length,
      hover: svg.querySelector('rect.cell title').textContent }));
    check('a regime map is a heat map of 3 x 2 labelled cells with their figures on hover',
      mapInfo.cells === 6 && mapInfo.legend >= 1 && /speed = 1200, G = 0: /.test(mapInfo.hover), JSON.stringify(mapInfo));
    const before = (await call('GET', '/v1/jobs?limit=1000')).jobs.length;
    await page.click('#plots svg[data-kind=regime_map] rect.cell[data-x="2400"][data-y="4"]');
    let clicked = null;
    for (let k = 0; k < 50 && !clicked; k++) {
      const list = (await call('GET', '/v1/jobs?limit=1000')).jobs;
      if (list.length > before) clicked = list[0];
      else await new Promise(res => setTimeout(res, 100));
    }
    let point = null;
    for (let k = 0; clicked && k < 100 && !point; k++) {
      if ((await call('GET', '/v1/jobs/' + clicked.id)).status === 'successful')
        point = (await call('GET', '/v1/jobs/' + clicked.id + '/result')).request;
      else await new Promise(res => setTimeout(res, 100));
    }
    check('a click on a map cell runs that point as a response (speed 2400, G 4)', point &&
      point.analysis === 'response' && point.speed === 2400 && point.G === 4, JSON.stringify(point && [point.speed, point.G]));
    check('no script errors', pageErrors.length === 0, pageErrors.join('; '));

  } finally {
    /* page errors say why a step failed: print them whatever ended the test */
    for (const e of pageErrors) console.log('page error: ' + e);
    await context.close();
    proc.kill('SIGTERM');
    await new Promise(resolve => proc.once('exit', resolve));
    fs.rmSync(tmp, { recursive: true, force: true });
  }
}

main().then(() => {
  console.log(`${passed} passed, ${failed} failed`);
  process.exit(failed ? 1 : 0);
}, err => {
  console.log('FAIL ' + (err.stack || err));
  console.log(`${passed} passed, ${failed + 1} failed`);
  process.exit(1);
});
