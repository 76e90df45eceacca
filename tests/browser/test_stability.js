/* The dashboard's stability views (clients/web/stability.js) in Debian's
 * chromium (playwright-core) against a real rotord.
 *
 *   node tests/browser/test_stability.js BUILD_DIR [SCREENSHOT.png]
 *
 * Starts BUILD_DIR/rotord on a free loopback port (no token) with a
 * temporary data directory, submits over HTTP the rub case of
 * docs/stability.md with a period doubling in the rub clearance (a brute-force
 * diagram with Lyapunov exponents, then its continuation with the doubled
 * branch) and a periodic orbit, and checks in the browser that
 *   1. the bifurcation result gets its lambda1 chart (one point per value);
 *   2. the continuation is drawn over that brute-force diagram: stable solid
 *      and unstable dashed pieces, the period doubling marked and named,
 *      lambda1 under it;
 *   3. the periodic orbit's Floquet multipliers are drawn;
 *   4. the form builds periodic and continuation requests (period, max
 *      points, doubled branch, a model path as the parameter; exponents only
 *      where the analysis has them),
 *      and a periodic orbit and a continuation submitted from it are plotted;
 *   5. no script errors;
 * and saves a screenshot.  Prints one line per check and "N passed, N failed".
 */
'use strict';

const { spawn } = require('child_process');
const fs = require('fs');
const http = require('http');
const os = require('os');
const path = require('path');
const { chromium } = require('playwright-core');

const build = path.resolve(process.argv[2] || 'build');
const shot = path.resolve(process.argv[3] || 'out/stability-dashboard.png');
const CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--no-first-run'];

let passed = 0, failed = 0;
function check(name, cond, detail) {
  if (cond) { passed++; console.log('PASS ' + name); } else { failed++; console.log('FAIL ' + name + (detail ? ': ' + detail : '')); }
  return cond;
}

function startDaemon(tmp) {
  const proc = spawn(path.join(build, 'rotord'), ['--listen', '127.0.0.1:0', '--data', path.join(tmp, 'data'),
    '--workers', '2'], { stdio: ['ignore', 'ignore', 'pipe'] });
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

function request(url, method, body) {
  return new Promise((resolve, reject) => {
    const data = body ? JSON.stringify(body) : null;
    const req = http.request(url, { method, headers: data ? { 'Content-Type': 'application/json', 'Content-Length': Buffer.byteLength(data) } : {} }, res => {
      let text = '';
      res.on('data', c => { text += c; });
      res.on('end', () => resolve({ status: res.statusCode, doc: text ? JSON.parse(text) : null }));
    });
    req.on('error', reject);
    if (data) req.write(data);
    req.end();
  });
}

async function runJob(url, body) {
  const { status, doc } = await request(url + '/v1/jobs', 'POST', body);
  if (status !== 202 && status !== 200) throw new Error(`submit: ${status} ${JSON.stringify(doc)}`);
  for (let i = 0; i < 120; i++) {
    const { doc: job } = await request(`${url}/v1/jobs/${doc.id}?wait=5`, 'GET');
    if (job.status === 'successful') return job.id;
    if (['failed', 'dismissed'].includes(job.status)) throw new Error(`job ${job.status}: ${JSON.stringify(job.error)}`);
  }
  throw new Error('job did not finish');
}

const LINEAR = { type: 'linear', kxx: 2e7, kyy: 2e7, cxx: 2000, cyy: 2000 };
const CASE = {
  speed: 2500, attitude: 'pitch', G: 5, rub: { disk1: true, disk2: true },
  model: { bearings: { bearing1: LINEAR, bearing2: LINEAR }, disks: { disk1: { rub: { mu: 0 } }, disk2: { rub: { mu: 0 } } } },
};

async function main() {
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'rotord-browser-'));
  const { proc, url } = await startDaemon(tmp);
  const context = await chromium.launchPersistentContext(path.join(tmp, 'profile'), {
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium', headless: true, args: CHROMIUM_ARGS,
    viewport: { width: 1280, height: 1400 },
  });
  try {
    const bif = await runJob(url, Object.assign({ analysis: 'bifurcation', output: { lyapunov: 1 },
      solver: { transient_revs: 100, record_revs: 32 },
      sweep: { param: 'rub.delta', from: 1.45e-5, to: 1.65e-5, step: 0.05e-5 } }, CASE));
    const cont = await runJob(url, Object.assign({ analysis: 'continuation',
      sweep: { param: 'rub.delta', from: 1.4e-5, to: 1.7e-5, step: 2e-7, doubled: true } }, CASE));
    const per = await runJob(url, { analysis: 'periodic', speed: 1000, solver: { transient_revs: 40 } });

    const page = context.pages()[0] || await context.newPage();
    const pageErrors = [];
    page.on('pageerror', e => pageErrors.push(String(e)));
    page.on('console', m => { if (m.type() === 'error') pageErrors.push(m.text()); });
    await page.goto(url + '/');
    const plot = async id => {
      await page.click(`#jobs tr[data-id="${id}"] button:text("plot")`, { timeout: 10000 });
      await page.waitForFunction(i => document.getElementById('result-panel').dataset.job === i, id);
    };

    await plot(bif);
    const lam = await page.waitForSelector('#plots svg[data-kind=lyapunov-diagram]', { timeout: 10000 });
    check('a bifurcation with exponents gets its lambda1 chart, one point per value',
      Number(await lam.getAttribute('data-points')) === 5 && (await lam.$$('circle.lambda1')).length === 5);

    await plot(cont);
    const c = await page.waitForSelector('#plots svg[data-kind=continuation]', { timeout: 10000 });
    const info = await c.evaluate(s => ({
      title: s.querySelector('text.title').textContent,
      stable: s.querySelectorAll('path.stable').length, unstable: s.querySelectorAll('path.unstable').length,
      bif: Number(s.dataset.bifurcations), points: Number(s.dataset.points),
      labels: [...s.querySelectorAll('text')].map(t => t.textContent),
      dots: s.querySelectorAll('circle').length,
    }));
    check('the continuation is drawn over the brute-force diagram', /over the brute-force diagram/.test(info.title) &&
      info.dots > 5, info.title);
    check('stable pieces solid, unstable dashed', info.stable >= 2 && info.unstable >= 1, JSON.stringify(info));
    check('the period doubling is marked and named', info.bif === 1 &&
      info.labels.some(l => /^period-doubling 1\.54/.test(l)), info.labels.join('|'));
    check('lambda1 is drawn under the branch', info.labels.includes('λ1 (1/s)'));
    fs.mkdirSync(path.dirname(shot), { recursive: true });
    await page.screenshot({ path: shot, fullPage: true });

    await plot(per);
    const f = await page.waitForSelector('#plots svg[data-kind=floquet]', { timeout: 10000 });
    check('the periodic orbit\'s Floquet multipliers are drawn', Number(await f.getAttribute('data-points')) > 10);

    // The form: a periodic orbit and a continuation submitted from it.
    const formRequest = async () => JSON.parse(await page.textContent('#request-json'));
    const submitted = async kind => {
      const before = await page.$eval('#result-panel', e => e.dataset.job || '');
      await page.click('#submit');
      await page.waitForFunction(([b, k]) => {
        const p = document.getElementById('result-panel');
        return p.dataset.job && p.dataset.job !== b && document.querySelector(`#plots svg[data-kind=${k}]`);
      }, [before, kind], { timeout: 30000 });
      return page.$(`#plots svg[data-kind=${kind}]`);
    };
    const NORUB = { disk1: false, disk2: false };
    await page.selectOption('select[name=analysis]', 'bifurcation');
    await page.click('details[data-for] > summary');
    await page.fill('input[name="output.lyapunov"]', '1');
    const withExponents = await formRequest();
    await page.selectOption('select[name=analysis]', 'periodic');
    check('periodic: speed, attitude, G, rub and period in the form; no sweep, no exponents field',
      await page.isVisible('input[name=speed]') && await page.isVisible('input[name="solver.period_revs"]') &&
      !await page.isVisible('input[name="sweep.from"]') && !await page.isVisible('input[name="output.lyapunov"]') &&
      withExponents.output && withExponents.output.lyapunov === 1);
    await page.fill('input[name=speed]', '1000');
    await page.selectOption('select[name=attitude]', 'pitch');
    await page.fill('input[name=G]', '5');
    await page.uncheck('input[name="rub.disk1"]');
    await page.uncheck('input[name="rub.disk2"]');
    await page.fill('input[name="solver.transient_revs"]', '40');
    await page.fill('input[name="solver.period_revs"]', '80');
    const preq = await formRequest();
    check('the form builds the periodic request', JSON.stringify(preq) === JSON.stringify({ analysis: 'periodic',
      speed: 1000, attitude: 'pitch', G: 5, rub: NORUB, solver: { transient_revs: 40, period_revs: 80 } }), JSON.stringify(preq));
    const pf = await submitted('floquet');
    check('a periodic orbit submitted from the form gets its Floquet chart', Number(await pf.getAttribute('data-points')) > 10);
    const csvOptions = () => page.$$eval('#csv-table option', os => os.map(o => o.value).join(' '));
    const pcsv = await csvOptions();
    check('its CSV tables: the multipliers first, the orbit\'s points', pcsv === 'multipliers poincare', pcsv);

    await page.selectOption('select[name=analysis]', 'continuation');
    check('continuation: the swept speed is greyed out, max points and doubled shown',
      await page.isDisabled('input[name=speed]') && await page.isVisible('input[name="sweep.max_points"]') &&
      await page.isVisible('input[name="sweep.doubled"]'));
    await page.fill('input[name="sweep.from"]', '1000');
    await page.fill('input[name="sweep.to"]', '1100');
    await page.fill('input[name="sweep.max_points"]', '3');
    await page.check('input[name="sweep.doubled"]');
    const creq = await formRequest();
    check('the form builds the continuation request', JSON.stringify(creq) === JSON.stringify({ analysis: 'continuation',
      attitude: 'pitch', G: 5, rub: NORUB, solver: { transient_revs: 40, period_revs: 80 },
      sweep: { param: 'speed', from: 1000, to: 1100, step: 50, max_points: 3, doubled: true } }), JSON.stringify(creq));
    await page.uncheck('input[name="sweep.doubled"]');
    await page.fill('input[name="sweep.path"]', 'rub.delta');
    const mreq = await formRequest();
    check('a model path typed in replaces the parameter, and the speed is then sent',
      mreq.sweep.param === 'rub.delta' && mreq.speed === 1000 && !await page.isDisabled('input[name=speed]'), JSON.stringify(mreq));
    await page.fill('input[name="sweep.path"]', '');
    const cs = await submitted('continuation');
    const cinfo = await cs.evaluate(s => ({ title: s.querySelector('text.title').textContent, points: Number(s.dataset.points),
      stable: s.querySelectorAll('path.stable').length }));
    check('a continuation submitted from the form gets its branch chart', /^Continuation \(T = 80 rev\)/.test(cinfo.title) &&
      cinfo.points >= 3 && cinfo.stable >= 1, JSON.stringify(cinfo));
    const ccsv = await csvOptions();
    check('its CSV tables: the branch, its bifurcations, its multipliers', ccsv === 'continuation bifurcation_points multipliers', ccsv);
    check('no script errors', pageErrors.length === 0, pageErrors.join('; '));
    console.log('screenshot ' + shot);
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
