" .nsv files (nsvla scenes, plans, plan tests and vocabulary).
autocmd BufRead,BufNewFile *.nsv setfiletype nsv
