"""Phoneme inventory: English and Swedish fully covered, unknown mnemonics fall back once."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from olga.speech import phonemes, tts
from olga.speech.models import get_model
from olga.speech.rules import PARAMETERS, target_table

ENGLISH = (
    "The quick brown fox jumps over the lazy dog. She sells sea shells by the sea shore; "
    "a thousand thoughtful judges measured the pleasure of the treasure. Why, oh why, did the "
    "boy enjoy the toy? Our hour is near, the tour is here, and the air over there is fair. "
    "Father calls: put the book in the cupboard, stop the clock, bring the ring, hurry! "
    "Water, butter, bottle, button, rhythm, little, didn't, wouldn't. Hello, how are you doing? "
    "The cat sat on the mat; the dog dug a bog. Judge, church, vision, azure, yes, one, ahead. "
    "Fire, hire, tired, appearing, various, during, extended, roses, false, unary, optionally."
)
SWEDISH = (
    "Hej, jag heter Olga och jag är en tecknad robotdam. Sju sjösjuka sjömän sköttes av sju "
    "skönsjungande sjuksköterskor. Kärnkraft, tjugo kjolar, stjärnor och skjortor. Fyra fula "
    "fåglar flög förbi. Vi äter fisk, potatis, smör och bröd. Överallt växer blåbär och lingon. "
    "Universitetet, telefon, yxa, ugn, byxor, lyssna, hus, hund, yrke, öga, öra, äpple, hörn, "
    "tjock, fjäll, rörd, bord, kort, ord, torsdag, fors, pärla, barn, mycket."
)


def _unlisted(text, voice):
    u = tts.synthesize(text, voice=voice)
    return sorted({s.phoneme for s in u.segments if not phonemes.lookup(s.phoneme).listed})


@pytest.mark.parametrize("voice", ["en", "en-us"])
def test_english_fully_covered(voice):
    assert _unlisted(ENGLISH, voice) == []


def test_swedish_fully_covered():
    assert _unlisted(SWEDISH, "sv") == []


def test_every_class_has_targets():
    table = target_table()
    for ph in phonemes.inventory().values():
        for c in ph.classes:
            assert c in table, (ph.name, c)
    for name in ("pause", "rest", "vowel", "consonant"):
        assert table[name].shape == (len(PARAMETERS),)


def test_clean_strips_stress_and_variant():
    assert phonemes.clean("'A:") == "A:"
    assert phonemes.clean(",i@3") == "i@3"
    assert phonemes.clean("R/2") == "R"
    assert phonemes.lookup("'aI").classes == ("a", "I")


def test_unknown_phoneme_falls_back_with_one_warning():
    with pytest.warns(phonemes.PhonemeWarning, match="'k#9'") as rec:
        a = phonemes.lookup("k#9")
        b = phonemes.lookup("'k#9")
    assert len([w for w in rec if "k#9" in str(w.message)]) == 1
    assert a.classes == b.classes == ("velar",) and not a.listed
    with pytest.warns(phonemes.PhonemeWarning):
        v = phonemes.lookup("Qx")
    assert v.classes == ("consonant",)
    with pytest.warns(phonemes.PhonemeWarning):
        v = phonemes.lookup("&&")
    assert v.classes == ("vowel",)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        phonemes.lookup("Qx")  # no second warning


LANGS = ["en", "sv", "de", "fr", "fi", "pl"]


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(text=st.text(alphabet=st.characters(codec="utf-8", categories=("L", "N", "P", "Zs")),
                    min_size=1, max_size=60),
       voice=st.sampled_from(LANGS), model=st.sampled_from(["rules", "cohen-massaro"]))
def test_random_text_never_crashes(text, voice, model):
    if not text.strip():
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", phonemes.PhonemeWarning)
        u = tts.synthesize(text, voice=voice)
        tracks = get_model(model).tracks(u)
    assert set(tracks) == set(PARAMETERS)
    for tr in tracks.values():
        assert np.all(np.isfinite(tr.values))
        assert tr.times[0] == 0.0 and tr.times[-1] <= u.duration + 1e-9
