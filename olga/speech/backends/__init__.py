"""Speech sources beyond eSpeak NG: each yields an :class:`olga.speech.tts.Utterance`.

- :mod:`.piper`: the Piper neural TTS backend (``olga[piper]``), registered as ``"piper"`` in
  the TTS registry (``olga.speech.tts``), so ``--voice piper:en_US-joe-medium`` works wherever
  a voice is named;
- :mod:`.sphinx`: loading PocketSphinx 5 (``olga[pocketsphinx]``): the model, the dictionary
  and a decoder for forced alignment, phone decoding or keyword spotting (shared by every part
  of Olga that listens);
- :mod:`.recorded`: a recording as an Utterance: aligned with its transcript, decoded into
  phones when there is none, or read with a Praat TextGrid;
- :mod:`.phonesets`: the data tables that map a source's phone symbols (Piper's IPA,
  PocketSphinx's ARPAbet) onto the inventory's eSpeak mnemonics (``olga.speech.phonemes``).

Every module imports its engine lazily; without the extra, the first use raises
:class:`olga.errors.MissingDependency` naming the pip command.  docs/speech.md, "Speech
sources", says how to add one.
"""
