"""The viewer in a browser: ``shadeview serve`` renders on this machine and streams frames to a web page.

``protocol`` validates what the page sends, ``frames`` composes and encodes what
it is sent, ``session`` paces one tab's frames, ``server`` is the aiohttp app
with its token and Origin checks, and ``page.html`` is the whole page.
"""
