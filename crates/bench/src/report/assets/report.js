(function () {
  function setup() {
    document.querySelectorAll('.compare').forEach(function (c) {
      var ref = document.getElementById(c.dataset.ref);
      var slider = c.querySelector('.slider');
      var imgs = slider.querySelectorAll('img');
      var top = slider.querySelector('.top');
      var select = c.querySelector('select');
      var range = c.querySelector('input');
      if (!ref) { return; }
      imgs[0].src = ref.src;
      function show() {
        var run = document.getElementById(select.value);
        if (run) { imgs[1].src = run.src; }
        imgs[1].style.width = slider.clientWidth + 'px';
        top.style.width = (100 - range.value) + '%';
      }
      select.addEventListener('change', show);
      range.addEventListener('input', show);
      show();
    });
    document.body.dataset.reportReady = '1';
  }
  if (document.readyState === 'loading') {
    document.addEventListener('DOMContentLoaded', setup);
  } else {
    setup();
  }
})();
