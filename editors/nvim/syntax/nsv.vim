" Syntax of .nsv files (grammar/nsv.md); the same classes as the VS Code grammar.
if exists('b:current_syntax')
  finish
endif

syntax case match

syntax match nsvDocComment "///\(/\)\@!.*$" contains=@Spell
syntax match nsvComment "//\(/\)\@!.*$" contains=@Spell
syntax match nsvComment "////.*$" contains=@Spell

syntax region nsvString start=+"+ skip=+\\\\\|\\"+ end=+"\|$+ oneline contains=nsvEscape
syntax match nsvEscape +\\[\\"nt]+ contained

syntax match nsvNumber "-\?\<\d\+\(\.\d\+\)\?\([eE][+-]\?\d\+\)\?\>"
syntax match nsvCode "\<[ENW]\d\{4}\>"

" Declarations and the names they declare.
syntax match nsvDeclaration "^\s*\zs\(type\|predicate\|primitive\|category\|verb\|relation\|particle\|filler\|word\|frame\|scene\|plan\|test\)\>" nextgroup=nsvDeclName skipwhite
syntax match nsvDeclName "\<[A-Za-z_][A-Za-z0-9_]*\>" contained
syntax match nsvKeyword "^\s*\zs\(alias\|pre\|eff\|goal\|noun\|attr\|region\|joint\|default\|fixture\|object\|init\|language\|problem\|interest\|compile\|check\|expect\)\>"
syntax keyword nsvKeyword hint when on ranges yaw at
syntax match nsvExpectKind "\(^\s*expect\s\+\)\@<=\(plan\|ops\|goal\|error\|warning\|note\|valid\)\>"

syntax match nsvPredicate "\<[A-Z][A-Za-z0-9_]*\ze("
syntax match nsvType "\<[A-Z][A-Za-z0-9_]*\>\((\)\@!"
syntax match nsvOperator "->\|!\||\|=\|\*"

highlight default link nsvDocComment SpecialComment
highlight default link nsvComment Comment
highlight default link nsvString String
highlight default link nsvEscape SpecialChar
highlight default link nsvNumber Number
highlight default link nsvCode Constant
highlight default link nsvDeclaration Keyword
highlight default link nsvDeclName Identifier
highlight default link nsvKeyword Keyword
highlight default link nsvExpectKind Keyword
highlight default link nsvPredicate Function
highlight default link nsvType Type
highlight default link nsvOperator Operator

let b:current_syntax = 'nsv'
