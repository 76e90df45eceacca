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
 *   7. a running job is cancelled from the job list;
 * and saves a screenshot of the paper case's plots.  Prints one line per check and "N passed, N failed".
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
  try {
    const page = context.pages()[0] || await context.newPage();
    const pageErrors = [], eventStreams = [];
    page.on('pageerror', e => pageErrors.push(String(e)));
    // Answers of 400 and 401 are part of the test; any other console error counts.
    page.on('console', m => {
      if (m.type() === 'error' && !/status of 40[01]/.test(m.text())) pageErrors.push(m.text());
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
    await page.click('#submit');
    const camp = await page.waitForSelector('#plots svg[data-kind=campbell]', { timeout: 30000 });
    const campText = await camp.$$eval('text', ts => ts.map(t => t.textContent));
    check('the Campbell chart has the modes, the 1x line and the critical speeds',
      Number(await camp.getAttribute('data-series')) === 13 && campText.includes('1x (f = Ω)') &&
      ['579', '1715', '2915'].every(c => campText.includes(c)), campText.slice(-8).join('|'));

    // Cancel a long sweep from the job list.
    await page.selectOption('select[name=analysis]', 'bifurcation');
    await page.fill('input[name="sweep.step"]', '2');
    await page.fill('input[name="solver.transient_revs"]', '300');
    await page.click('#submit');
    await page.click('#jobs tr:first-child button:text("cancel")', { timeout: 10000 });
    check('a running job is cancelled from the job list',
      !!await page.waitForSelector('#jobs tr:first-child[data-status=dismissed]', { timeout: 10000 }));
    check('no script errors', pageErrors.length === 0, pageErrors.join('; '));

  } finally {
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
