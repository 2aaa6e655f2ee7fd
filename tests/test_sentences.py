"""Cutting texts into sentences (olga.speech.sentences): abbreviations, numbers, SSML, limits."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from olga.speech.sentences import split
from olga.speech.ssml import check_ssml


def texts(text, **kw):
    return [p.text.strip() for p in split(text, **kw)]


def test_sentences_end_at_full_stops_question_and_exclamation_marks():
    assert texts("One fish. Two fish? Red fish! Blue fish") == [
        "One fish.", "Two fish?", "Red fish!", "Blue fish"]


def test_titles_initials_and_abbreviations_do_not_end_a_sentence():
    assert texts("Dr. Smith met Mr. J. R. R. Tolkien at No. 5 Baker St. in London. "
                 "They talked, e.g. about Fig. 3 vs. Fig. 4. Then they left.") == [
        "Dr. Smith met Mr. J. R. R. Tolkien at No. 5 Baker St. in London.",
        "They talked, e.g. about Fig. 3 vs. Fig. 4.", "Then they left."]


def test_an_abbreviation_at_the_end_of_a_sentence_ends_it_before_a_capital():
    assert texts("We bought apples, pears, etc. Then we went home.") == [
        "We bought apples, pears, etc.", "Then we went home."]
    assert texts("He came at 3 p.m. and left at 5 p.m. The end.") == [
        "He came at 3 p.m. and left at 5 p.m.", "The end."]


def test_numbers_and_decimal_points_stay_whole_and_a_year_can_end_a_sentence():
    assert texts("Pi is 3.14159 and it costs $1,000.50 today. It was built in 1937. "
                 "Version 2.0 is out.") == [
        "Pi is 3.14159 and it costs $1,000.50 today.", "It was built in 1937.",
        "Version 2.0 is out."]


def test_ellipses_quotes_and_brackets():
    assert texts('He waited... and waited. "Stop!" she said. "Why?" He asked. (It was late.) '
                 "Fine.") == ["He waited... and waited.", '"Stop!" she said.', '"Why?"',
                              "He asked.", "(It was late.)", "Fine."]


def test_a_blank_line_is_always_a_boundary():
    assert texts("A title without a stop\n\nThe first paragraph starts here") == [
        "A title without a stop", "The first paragraph starts here"]


def test_long_sentences_are_cut_at_a_clause_then_at_a_word_then_anywhere():
    clauses = "we went up the hill, " * 30
    pieces = texts(clauses, max_chars=100)
    assert all(len(p) <= 100 for p in pieces) and len(pieces) > 5
    assert all(p.endswith(",") for p in pieces[:-1])  # at the clause ends
    words = "word " * 200
    pieces = texts(words, max_chars=60)
    assert all(len(p) <= 60 for p in pieces)
    assert all(set(p.split()) == {"word"} for p in pieces)  # never inside a word
    giant = "x" * 250
    assert [len(p) for p in texts(giant, max_chars=100)] == [100, 100, 50]


@settings(max_examples=60, deadline=None)
@given(st.text(alphabet=st.sampled_from(list("abc XYZ.,!?\n\"'()0123456789")), max_size=400),
       st.integers(min_value=20, max_value=120))
def test_pieces_cover_the_text_in_order_and_keep_to_the_limit(text, limit):
    pieces = split(text, max_chars=limit)
    at = 0
    for p in pieces:
        assert text[at:p.start].strip() == ""  # only white space is left out
        assert p.text == text[p.start:p.end]
        assert len(p.text) <= limit
        at = p.end
    assert text[at:].strip() == ""


def test_ssml_pieces_are_documents_of_their_own_with_open_elements_reopened():
    doc = ('<speak xml:lang="en">Hello <mark name="a"/> there. <prosody rate="slow">Slow one. '
           'Slow <break time="300ms"/> two.</prosody> Back <s>in a sentence</s> now.</speak>')
    pieces = [p.text for p in split(doc, ssml=True)]
    for p in pieces:
        check_ssml(p)
        assert p.startswith('<speak xml:lang="en">') and p.endswith("</speak>")
    assert pieces[0] == '<speak xml:lang="en">Hello <mark name="a"/> there. </speak>'
    assert pieces[1] == '<speak xml:lang="en"><prosody rate="slow">Slow one. </prosody></speak>'
    assert '<break time="300ms"/>' in pieces[2] and pieces[2].count("<prosody") == 1
    assert any("<s>in a sentence</s>" in p for p in pieces)
    assert sum(p.count('<mark name="a"/>') for p in pieces) == 1


def test_an_ssml_fragment_without_a_root_is_cut_too():
    pieces = [p.text for p in split('One. <break time="1s"/> Two.', ssml=True)]
    assert pieces == ['One. <break time="1s"/> ', "Two."]


def test_the_limit_must_leave_room_for_a_word():
    with pytest.raises(ValueError, match="at least 20"):
        split("a b c", max_chars=5)
